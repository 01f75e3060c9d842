// depth-single (paper §3, render/src clip/DepthSingle): one layer, the nearest surface of the
// clip mesh; the ray is inside the object behind it. The family's march does it all.
#ifdef CLIP_HAS_DEPTH_SINGLE

void clipDepthBegin_DEPTH_SINGLE(inout ClipState state, int i, VoxelRay ray, vec2 ndc) {}

#endif
