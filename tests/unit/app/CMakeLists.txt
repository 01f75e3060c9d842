volclip_add_test(SliceViewTest
    SliceViewTest.cpp
    LIBS volclip_viewer)

# The viewer's session without a window: a headless context is enough.
volclip_add_test(ViewerSessionGLTest
    ViewerSessionGLTest.cpp
    LIBS volclip_viewer)

volclip_add_test(PresetTest
    PresetTest.cpp
    LIBS volclip::scene)

# What dropped files open as, and the spec they make (no window).
volclip_add_test(OpenDataTest
    OpenDataTest.cpp
    LIBS volclip_viewer)
