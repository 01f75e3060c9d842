# The render core (render/core), shared by the GPU renderer and the reference (no GL): shader
# sources and bindings, transfer functions, cameras, blocks, tags, clip objects and their
# transforms, rays and ray-mesh intersection, overlays' samples and colours.
volclip_add_test(RenderCoreTest
    ShaderSourceTest.cpp
    BindingsTest.cpp
    TransferFunctionTest.cpp
    CameraTest.cpp
    BlockGridTest.cpp
    TagsTest.cpp
    ClipVolumeTest.cpp
    ClipTransformsTest.cpp
    RayGeometryTest.cpp
    RayMeshIntersectorTest.cpp
    OverlayTest.cpp
    LIBS volclip::render_core volclip::segmentation)
