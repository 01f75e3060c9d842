// depth-pair (paper §4/§5, render/src clip/DepthPair): layer 0 holds the nearest front face,
// layer 1 the nearest back face of a convex clip mesh.
#ifdef CLIP_HAS_DEPTH_PAIR

void clipDepthBegin_DEPTH_PAIR(inout ClipState state, int i, VoxelRay ray, vec2 ndc)
{
    if (layerT(ray, ndc, clipLayerFirst[i]) >= NO_CROSSING &&
        layerT(ray, ndc, clipLayerFirst[i] + 1) < NO_CROSSING) {
        // A back face but no front face: the eye is inside the (convex) object up to it.
        state.inside[i] = true;
        state.next[i] += 1;
    }
}

#endif
