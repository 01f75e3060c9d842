# The viewer's parts without a window and without GL: the slice views, what dropped files open
# as and the spec they make, the input queue in front of Dear ImGui (a real ImGui context), where
# the layouts put the four views, the clip handles' geometry, the overlays' colour bars.
volclip_add_test(AppTest
    SliceViewTest.cpp
    OpenDataTest.cpp
    InputQueueTest.cpp
    ViewLayoutTest.cpp
    ClipHandlesTest.cpp
    ColourBarTest.cpp
    LIBS volclip_viewer PkgConfig::IMGUI PkgConfig::GLFW)

# The viewer's session without a window: a headless context is enough.
volclip_add_test(AppGLTest
    ViewerSessionGLTest.cpp
    LIBS volclip_viewer volclip::scene_gpu)
