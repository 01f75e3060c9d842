include(GoogleTest)

add_library(volclip_test_support STATIC support/ImageCompare.cpp support/TestData.cpp)
target_include_directories(volclip_test_support PUBLIC support)
target_link_libraries(volclip_test_support PUBLIC volclip::io GTest::gtest PRIVATE volclip_warnings)
target_compile_definitions(volclip_test_support PUBLIC
    VOLCLIP_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output")

# DICOM series written with GDCM, for the tests of the DICOM reader.
add_library(volclip_test_dicom STATIC support/DicomWriter.cpp)
target_include_directories(volclip_test_dicom PUBLIC support)
target_link_libraries(volclip_test_dicom PUBLIC glm::glm GTest::gtest PRIVATE gdcmMSFF volclip_warnings)

# Under the sanitizers, Mesa's driver is kept loaded for the whole life of a GL test's process.
# EGL loads it for each context and unloads it when the context goes; what it allocated for its
# own global state is then unreachable, and LeakSanitizer reports it as leaked from an unknown
# module (the driver is no longer mapped when the leak check runs), so no suppression by library
# name could apply. Loaded once more at start-up, it stays mapped and those allocations stay
# reachable, while leak checks stay on for everything else. The ASan runtime must come first.
if(VOLCLIP_SANITIZE)
    find_file(VOLCLIP_MESA_DRIVER swrast_dri.so
        PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/dri /usr/lib/dri NO_DEFAULT_PATH)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
        OUTPUT_VARIABLE VOLCLIP_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(VOLCLIP_MESA_DRIVER AND EXISTS "${VOLCLIP_ASAN_RUNTIME}")
        set(VOLCLIP_GL_TEST_ENVIRONMENT "LD_PRELOAD=${VOLCLIP_ASAN_RUNTIME}:${VOLCLIP_MESA_DRIVER}")
    else()
        message(WARNING "Mesa's swrast_dri.so or the ASan runtime not found: GL tests may report "
            "the driver's unloaded allocations as leaks")
    endif()
endif()

# Every unit test executable (all but the CLI tests): what scripts/sanitize.sh builds and runs.
add_custom_target(unit-tests)

# volclip_add_test(NAME source... LIBS lib...): one GoogleTest executable, each test case a CTest
# test labelled `unit`, or `cli` for the CLI tests under tests/cli, which run the release binary
# (one label: gtest_discover_tests passes a property's value on only when it is not a list).
# Names ending in GLTest need a headless GL context (ctest -R GLTest selects them).
function(volclip_add_test name)
    # NO_SUPPORT: without tests/support (which links io), for the base library's own test, so
    # that nothing of the other libraries is within its reach.
    cmake_parse_arguments(ARG "NO_SUPPORT" "" "LIBS" ${ARGN})
    add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
    if(NOT ARG_NO_SUPPORT)
        target_link_libraries(${name} PRIVATE volclip_test_support)
    endif()
    target_link_libraries(${name} PRIVATE GTest::gtest_main volclip_warnings ${ARG_LIBS})
    # Image tolerances are written with designated initializers that leave the other bounds at
    # their defaults; GCC 12 warns about every such member (-Wextra), which is their point.
    target_compile_options(${name} PRIVATE -Wno-missing-field-initializers)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    if(CMAKE_CURRENT_SOURCE_DIR MATCHES "/tests/cli$")
        set(kind cli)
    else()
        set(kind unit)
        add_dependencies(unit-tests ${name})
        set_property(GLOBAL APPEND PROPERTY VOLCLIP_UNIT_TEST_EXECUTABLES ${name})
    endif()
    # GL tests make debug contexts, and each test fails on a GL error their debug output
    # records (support/GlDebugCheck.cpp).
    if(name MATCHES "GLTest$")
        target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/GlDebugCheck.cpp)
        target_link_libraries(${name} PRIVATE volclip::gl)
    endif()
    set(environment "")
    if(name MATCHES "GLTest$" AND VOLCLIP_GL_TEST_ENVIRONMENT)
        set(environment ENVIRONMENT "${VOLCLIP_GL_TEST_ENVIRONMENT}")
    endif()
    # The sanitizers slow the GL tests' own code (the reference renderer) about threefold.
    set(timeout 300)
    if(VOLCLIP_SANITIZE)
        set(timeout 900)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
        PROPERTIES TIMEOUT ${timeout} LABELS ${kind} ${environment})
endfunction()

# The image checks themselves (tests/support/ImageCompare).
volclip_add_test(ImageCompareTest unit/support/ImageCompareTest.cpp)

# One folder per library under unit/, with one executable named after it, and a second one
# for its GL tests where it has both: <Lib>Test needs no GL, <Lib>GLTest makes a headless context.
add_subdirectory(unit/core)         # CoreTest
add_subdirectory(unit/io)           # IoTest
add_subdirectory(unit/segmentation) # SegmentationTest
add_subdirectory(unit/render_core)  # RenderCoreTest
add_subdirectory(unit/gl)           # GlGLTest
add_subdirectory(unit/render)       # RenderTest, RenderGLTest (and SeededLeakGLTest)
add_subdirectory(unit/reference)    # ReferenceTest
add_subdirectory(unit/scene)        # SceneTest
add_subdirectory(unit/batch)        # BatchTest
add_subdirectory(unit/app)          # AppTest, AppGLTest
add_subdirectory(cli)

# The Python module's tests (tests/python, pytest under Debian's /usr/bin/python3): one CTest
# test per file, PythonTest.NAME for tests/python/test_NAME.py, labelled `python`
# (ctest -L python). They need the module's target, volclip_python (python/CMakeLists.txt),
# built into build/python; a missing Python package or data file skips, and fails under
# VOLCLIP_TEST_REQUIRE_ALL (tests/python/conftest.py).
if(TARGET volclip_python)
    if(NOT Python_EXECUTABLE)
        set(Python_EXECUTABLE /usr/bin/python3)
    endif()
    # pytest makes --basetemp itself but not the folder above it: made here, so that the first
    # test of a fresh build folder finds it.
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test-output/python)
    file(GLOB pythonTestFiles CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
    foreach(testFile ${pythonTestFiles})
        get_filename_component(testName ${testFile} NAME_WE)
        string(REGEX REPLACE "^test_" "" testName ${testName})
        add_test(NAME PythonTest.${testName}
            COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs
                --basetemp=${CMAKE_BINARY_DIR}/test-output/python/${testName}
                --junitxml=${CMAKE_BINARY_DIR}/test-output/python/${testName}.xml ${testFile})
        set_tests_properties(PythonTest.${testName} PROPERTIES TIMEOUT 300 LABELS python
            ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VOLCLIP_BINARY=$<TARGET_FILE:volclip>;VOLCLIP_BUILD_DIR=${CMAKE_BINARY_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
    endforeach()
endif()

# .ci/run itself: a failing step, a skipped test and a deliberately broken build must each fail
# it (tests/ci/CiRunTest.sh; about 10 s, the broken build stops at its first compile).
add_test(NAME CiRunTest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci/CiRunTest.sh ${PROJECT_SOURCE_DIR}
    ${CMAKE_BINARY_DIR}/test-output/ci-run)
set_tests_properties(CiRunTest PROPERTIES TIMEOUT 600)

# The unit test executables, one per line, for scripts/sanitize.sh to check that the label
# `unit` selects tests of every one of them.
get_property(unitTestExecutables GLOBAL PROPERTY VOLCLIP_UNIT_TEST_EXECUTABLES)
list(JOIN unitTestExecutables "\n" unitTestLines)
file(WRITE ${CMAKE_BINARY_DIR}/unit-test-executables.txt "${unitTestLines}\n")
