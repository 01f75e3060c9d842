volclip_add_test(RenderCoreTest
    ShaderSourceTest.cpp
    TransferFunctionTest.cpp
    CameraTest.cpp
    BlockGridTest.cpp
    TagsTest.cpp
    ClipVolumeTest.cpp
    RayGeometryTest.cpp
    RayMeshIntersectorTest.cpp
    LIBS volclip::render_core volclip::reference volclip::segmentation)

volclip_add_test(RayCasterGLTest
    RayCasterGLTest.cpp
    LIBS volclip::render volclip::reference)

volclip_add_test(ClipGLTest
    ClipGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)

volclip_add_test(TagGLTest
    TagGLTest.cpp
    FadeGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)

volclip_add_test(OracleGLTest
    OracleGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)
