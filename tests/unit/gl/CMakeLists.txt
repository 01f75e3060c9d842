# The GL library (render/gl): internal and GL failures (volclip::InternalError), and the debug
# output check of the GL tests (tests/support/GlDebugCheck.cpp).
volclip_add_test(GlGLTest
    GlErrorGLTest.cpp
    LIBS volclip::gl)
