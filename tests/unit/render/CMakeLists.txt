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
    ReferencePickTest.cpp
    LIBS volclip::render_core volclip::reference volclip::segmentation)

volclip_add_test(RayCasterGLTest
    RayCasterGLTest.cpp
    LIBS volclip::render volclip::reference)

volclip_add_test(ClipGLTest
    ClipGLTest.cpp
    ClipTechniquesTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)
# ClipTechniquesTest reads the technique table of the render library's own sources.
target_include_directories(ClipGLTest PRIVATE ${PROJECT_SOURCE_DIR}/render/src)

volclip_add_test(TagGLTest
    TagGLTest.cpp
    FadeGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)

volclip_add_test(OracleGLTest
    OracleGLTest.cpp
    LIBS volclip::render volclip::reference volclip::segmentation)

# Internal and GL failures (volclip::InternalError), and the debug output check of the GL tests.
volclip_add_test(GlErrorGLTest
    GlErrorGLTest.cpp
    LIBS volclip::gl)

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
