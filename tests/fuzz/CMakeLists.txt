# libFuzzer harnesses of the readers (docs/robustness.md): opt-in with VOLCLIP_FUZZ, clang only,
# in a build folder of their own (scripts/fuzz.sh):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#       -DVOLCLIP_FUZZ=ON -DVOLCLIP_BUILD_TESTS=OFF && cmake --build build-fuzz --target fuzzers
# The top-level CMakeLists.txt instruments every library for coverage and ASan/UBSan; here each
# harness gets libFuzzer's main(). The seed corpora are written at build time into
# build-fuzz/fuzz-seeds/<Fuzzer>/ by MakeFuzzSeeds, from generators, the shipped presets,
# mricron-data's files and pydicom's and dicom3tools' DICOM files.

set(VOLCLIP_MRICRON_TEMPLATES "/usr/share/mricron/templates" CACHE PATH
    "mricron-data's templates folder, where the real-file seeds come from")
set(VOLCLIP_PYDICOM_TEST_FILES "/usr/lib/python3/dist-packages/pydicom/data/test_files" CACHE PATH
    "python3-pydicom's test files, where the DICOM seeds come from")
set(VOLCLIP_DICOM3TOOLS_EXAMPLES "/usr/share/doc/dicom3tools/examples" CACHE PATH
    "dicom3tools' example files, more DICOM seeds where installed")

add_library(volclip_fuzz_input STATIC FuzzInput.cpp)
target_include_directories(volclip_fuzz_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(volclip_fuzz_input PRIVATE volclip_warnings)

add_custom_target(fuzzers)

# volclip_add_fuzzer(NAME SOURCES file... [LIBS lib...] [DEFINITIONS def...])
function(volclip_add_fuzzer name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE volclip_fuzz_input volclip_warnings ${ARG_LIBS})
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzzers ${name})
endfunction()

# io::readImage goes by the file name; the NIfTI harness names its input .hdr, which reads
# single files (n+1), .hdr/.img pairs (ni1, the .img beside it) and Analyze headers alike.
volclip_add_fuzzer(NiftiFuzzer SOURCES ImageFuzzer.cpp LIBS volclip::io
    DEFINITIONS VOLCLIP_FUZZ_HEADER_FILE="input.hdr")
volclip_add_fuzzer(NrrdFuzzer SOURCES ImageFuzzer.cpp LIBS volclip::io
    DEFINITIONS VOLCLIP_FUZZ_HEADER_FILE="input.nrrd")
volclip_add_fuzzer(MetaImageFuzzer SOURCES ImageFuzzer.cpp LIBS volclip::io
    DEFINITIONS VOLCLIP_FUZZ_HEADER_FILE="input.mha")
# .mgz: the MGH reader takes plain and gzipped data under either name.
volclip_add_fuzzer(MghFuzzer SOURCES ImageFuzzer.cpp LIBS volclip::io
    DEFINITIONS VOLCLIP_FUZZ_HEADER_FILE="input.mgz")
volclip_add_fuzzer(MeshFuzzer SOURCES MeshFuzzer.cpp LIBS volclip::io)
volclip_add_fuzzer(SurfaceFuzzer SOURCES SurfaceFuzzer.cpp LIBS volclip::io)
volclip_add_fuzzer(LabelTableFuzzer SOURCES LabelTableFuzzer.cpp LIBS volclip::io)
# The DICOM reader: volclip's parser, its RLE decoder and GDCM's codecs behind them.
volclip_add_fuzzer(DicomFuzzer SOURCES DicomFuzzer.cpp LIBS volclip::io)

# The preset reader: the scene library (no GL, no ImGui, no VTK rendering).
volclip_add_fuzzer(PresetFuzzer SOURCES PresetFuzzer.cpp LIBS volclip::scene)

add_executable(MakeFuzzSeeds MakeFuzzSeeds.cpp)
target_link_libraries(MakeFuzzSeeds PRIVATE volclip_fuzz_input volclip::io ZLIB::ZLIB
    volclip_warnings)
file(GLOB presetFiles CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/presets/*.json)
set(seedsStamp ${CMAKE_CURRENT_BINARY_DIR}/fuzz-seeds.stamp)
add_custom_command(OUTPUT ${seedsStamp}
    COMMAND MakeFuzzSeeds ${CMAKE_BINARY_DIR}/fuzz-seeds ${PROJECT_SOURCE_DIR}/presets
        ${VOLCLIP_MRICRON_TEMPLATES} ${VOLCLIP_PYDICOM_TEST_FILES} ${VOLCLIP_DICOM3TOOLS_EXAMPLES}
    COMMAND ${CMAKE_COMMAND} -E touch ${seedsStamp}
    DEPENDS MakeFuzzSeeds ${presetFiles}
    COMMENT "Writing the fuzz seed corpora"
    VERBATIM)
add_custom_target(fuzz_seeds DEPENDS ${seedsStamp})
add_dependencies(fuzzers fuzz_seeds)
