cmake_minimum_required(VERSION 3.20)
# C is enabled because VTK's exported targets need it (VTK::mpi fails to configure otherwise).
project(volclip VERSION 0.3.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VOLCLIP_WERROR "Treat warnings as errors" OFF)
option(VOLCLIP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VOLCLIP_TSAN "Build with ThreadSanitizer (the viewer's threads; scripts/sanitize.sh)" OFF)
option(VOLCLIP_SHADERS_FROM_SOURCE "Read shaders from the source tree at run time (hot reload)" OFF)
option(VOLCLIP_BUILD_TESTS "Build the test suite" ON)
option(VOLCLIP_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang, own build folder)" OFF)
option(VOLCLIP_PYTHON "Build the volclip Python module (python/, pybind11) into build/python" ON)

# The Python module is a shared object that links the static libraries: all code is
# position-independent.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_library(volclip_warnings INTERFACE)
target_compile_options(volclip_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(VOLCLIP_WERROR)
    # GCC 12 reports -Wrestrict inside libstdc++'s std::string operator+ at -O3, a known false
    # positive (GCC bug 105329); it stays a warning so real warnings still fail CI.
    target_compile_options(volclip_warnings INTERFACE -Werror -Wno-error=restrict)
endif()
if(VOLCLIP_SANITIZE)
    # No recovery: a UBSan report ends the test with an error instead of scrolling past.
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
        -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address,undefined)
endif()
if(VOLCLIP_TSAN)
    add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
    add_link_options(-fsanitize=thread)
endif()
if(VOLCLIP_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
        message(FATAL_ERROR "VOLCLIP_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
    endif()
    # Every library the harnesses link gets coverage feedback and ASan/UBSan; tests/fuzz adds
    # libFuzzer's main to the harnesses alone.
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
        -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(glm REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(Threads REQUIRED)
find_package(OpenMesh REQUIRED)
# DICOM (libgdcm-dev): the plain GDCM libraries, not its VTK classes.
set(GDCM_SKIP_USE_VTK ON)
find_package(GDCM REQUIRED)
find_package(VTK REQUIRED COMPONENTS
    CommonCore CommonDataModel FiltersCore FiltersGeneral RenderingCore RenderingOpenGL2
    RenderingVolume RenderingVolumeOpenGL2 InteractionStyle
    # Only for IoTest's VtkCrossReadTest.cpp (tests/unit/io): VTK's own readers of the files
    # volclip writes.
    IOImage IOGeometry IOPLY)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(segmentation)
add_subdirectory(render)
add_subdirectory(scene)
add_subdirectory(movie)
add_subdirectory(batch)
add_subdirectory(app)
if(VOLCLIP_PYTHON AND NOT VOLCLIP_FUZZ)
    add_subdirectory(python)
endif()

if(VOLCLIP_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    add_subdirectory(tests)
endif()
if(VOLCLIP_FUZZ)
    add_subdirectory(tests/fuzz)
endif()
