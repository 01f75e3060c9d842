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
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

add_subdirectory(unit/io)
add_subdirectory(unit/segmentation)
add_subdirectory(unit/render)
add_subdirectory(unit/app)
add_subdirectory(cli)
