// depth-peel (beyond the paper, render/src clip/DepthPeel): every layer of the clip mesh, sorted;
// the ray starts inside when the eye is (clipEyeInside), and each crossing flips it. The
// family's march does it all.
#ifdef CLIP_HAS_DEPTH_PEEL

void clipDepthBegin_DEPTH_PEEL(inout ClipState state, int i, VoxelRay ray, vec2 ndc) {}

#endif
