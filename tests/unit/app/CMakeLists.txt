volclip_add_test(SliceViewTest
    SliceViewTest.cpp
    LIBS volclip_viewer)

# The viewer's session without a window: a headless context is enough.
volclip_add_test(ViewerSessionGLTest
    ViewerSessionGLTest.cpp
    LIBS volclip_viewer volclip::scene_gpu)

volclip_add_test(PresetTest
    PresetTest.cpp
    LIBS volclip::scene)

# What dropped files open as, and the spec they make (no window).
volclip_add_test(OpenDataTest
    OpenDataTest.cpp
    LIBS volclip_viewer)

# The input queue in front of Dear ImGui (a real ImGui context, no window, no GL).
volclip_add_test(InputQueueTest
    InputQueueTest.cpp
    LIBS volclip_viewer PkgConfig::IMGUI PkgConfig::GLFW)

# Where the layouts put the four views (no window).
volclip_add_test(ViewLayoutTest
    ViewLayoutTest.cpp
    LIBS volclip_viewer)

# The clip handles' geometry (no window, no GL).
volclip_add_test(ClipHandlesTest
    ClipHandlesTest.cpp
    LIBS volclip_viewer)
