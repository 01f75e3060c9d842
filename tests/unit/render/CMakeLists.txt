# The GPU renderer (render), without GL: the clip technique table against the names and shaders.
volclip_add_test(RenderTest
    ClipTechniquesTest.cpp
    LIBS volclip::render)
# ClipTechniquesTest reads the technique table of the render library's own sources.
target_include_directories(RenderTest PRIVATE ${PROJECT_SOURCE_DIR}/render/src)

# The GPU ray caster on a headless context, against the CPU reference and the oracles: the ray
# caster, clip objects, tags, fading, overlays, GPU memory.
volclip_add_test(RenderGLTest
    RayCasterGLTest.cpp
    ClipGLTest.cpp
    TagGLTest.cpp
    FadeGLTest.cpp
    OracleGLTest.cpp
    OverlayGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)

# Under the sanitizers only: leak checking must report a leak of volclip's own in a GL process
# (SeededLeakGLTest.cpp says why). Passes only on a report that names the leaking file.
if(VOLCLIP_SANITIZE)
    add_executable(SeededLeakGLTest SeededLeakGLTest.cpp)
    target_link_libraries(SeededLeakGLTest PRIVATE volclip::render volclip_warnings)
    set_target_properties(SeededLeakGLTest PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    add_dependencies(unit-tests SeededLeakGLTest)
    add_test(NAME SeededLeakGLTest COMMAND SeededLeakGLTest)
    set_property(GLOBAL APPEND PROPERTY VOLCLIP_UNIT_TEST_EXECUTABLES SeededLeakGLTest)
    set_tests_properties(SeededLeakGLTest PROPERTIES LABELS unit
        ENVIRONMENT "${VOLCLIP_GL_TEST_ENVIRONMENT}"
        PASS_REGULAR_EXPRESSION "LeakSanitizer: detected memory leaks.*leakSixtyFourBytes.*SeededLeakGLTest.cpp")
endif()
