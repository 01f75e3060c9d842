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

# volclip_add_test(NAME source... LIBS lib...): one GoogleTest executable, each test case a CTest
# test. Names ending in GLTest need a headless GL context (ctest -R GLTest selects them).
function(volclip_add_test name)
    cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
    add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
    target_link_libraries(${name} PRIVATE volclip_test_support GTest::gtest_main volclip_warnings
        ${ARG_LIBS})
    # Image tolerances are written with designated initializers that leave the other bounds at
    # their defaults; GCC 12 warns about every such member (-Wextra), which is their point.
    target_compile_options(${name} PRIVATE -Wno-missing-field-initializers)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# The image checks themselves (tests/support/ImageCompare).
volclip_add_test(ImageCompareTest unit/support/ImageCompareTest.cpp)

add_subdirectory(unit/io)
add_subdirectory(unit/segmentation)
add_subdirectory(unit/render)
add_subdirectory(unit/app)
add_subdirectory(cli)

# .ci/run itself: a failing step, a skipped test and a deliberately broken build must each fail
# it (tests/ci/CiRunTest.sh; about 10 s, the broken build stops at its first compile).
add_test(NAME CiRunTest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci/CiRunTest.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(CiRunTest PROPERTIES TIMEOUT 600)
