# The CLI as users script it: the real binary, its exit codes, messages and files.
volclip_add_test(CliTest CliTest.cpp ExportTest.cpp DicomTreeCliTest.cpp SurfaceCliTest.cpp MghCliTest.cpp
    OverlayCliTest.cpp
    CliRun.cpp)
add_dependencies(CliTest volclip)
target_compile_definitions(CliTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>"
    VOLCLIP_PRESETS_DIR="${PROJECT_SOURCE_DIR}/presets"
    VOLCLIP_MAKE_DICOM_TREE="${PROJECT_SOURCE_DIR}/tests/support/make_dicom_tree.py"
    VOLCLIP_NIBABEL_SURFACES="${PROJECT_SOURCE_DIR}/tests/support/nibabel_surfaces.py")
target_link_libraries(CliTest PRIVATE nlohmann_json::nlohmann_json volclip_test_dicom
    volclip::segmentation)

# `volclip movie`: its movies decoded again with OpenCV's VideoCapture.
volclip_add_test(MovieCliTest MovieCliTest.cpp CliRun.cpp)
add_dependencies(MovieCliTest volclip)
target_compile_definitions(MovieCliTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>")
target_link_libraries(MovieCliTest PRIVATE opencv_core opencv_imgproc opencv_videoio
    nlohmann_json::nlohmann_json)

# Real mouse and key events (XTest) for the viewer's window test.
find_package(X11 REQUIRED)
if(X11_XTest_FOUND)
    add_executable(volclip-xinput XInput.cpp)
    target_link_libraries(volclip-xinput PRIVATE X11::X11 X11::Xtst volclip_warnings)
    set_target_properties(volclip-xinput PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    add_dependencies(CliTest volclip-xinput)
    target_compile_definitions(CliTest PRIVATE VOLCLIP_XINPUT="$<TARGET_FILE:volclip-xinput>")
else()
    # The test still runs, and says what is missing: a failure on CI, a skip for a user.
    message(WARNING "XTest not found (libxtst-dev): CliTest.TheViewerAnswersRealMouseAndKeysUnderXvfb cannot run")
    target_compile_definitions(CliTest PRIVATE VOLCLIP_XINPUT="")
endif()

# Real X input to the viewer (XTest) under Xvfb: typing, drags, the file browser.
volclip_add_test(ViewerInputTest ViewerInputTest.cpp CliRun.cpp)
add_dependencies(ViewerInputTest volclip)
target_compile_definitions(ViewerInputTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>")
target_link_libraries(ViewerInputTest PRIVATE nlohmann_json::nlohmann_json)
if(TARGET volclip-xinput)
    add_dependencies(ViewerInputTest volclip-xinput)
    target_compile_definitions(ViewerInputTest PRIVATE VOLCLIP_XINPUT="$<TARGET_FILE:volclip-xinput>")
else()
    target_compile_definitions(ViewerInputTest PRIVATE VOLCLIP_XINPUT="")
endif()

# The catalogue of bad input (docs/robustness.md), through the binary.
volclip_add_test(BadInputCatalogueTest BadInputCatalogueTest.cpp CliRun.cpp)
add_dependencies(BadInputCatalogueTest volclip)
target_compile_definitions(BadInputCatalogueTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>")
target_link_libraries(BadInputCatalogueTest PRIVATE volclip_test_dicom)

# Hostile input (files made at test time from mricron-data's): sizes, confinement, messages.
volclip_add_test(HostileInputTest HostileInputTest.cpp CliRun.cpp)
add_dependencies(HostileInputTest volclip)
target_compile_definitions(HostileInputTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>"
    VOLCLIP_HOSTILE_INPUTS="${PROJECT_SOURCE_DIR}/tests/support/make_hostile_inputs.py")
target_link_libraries(HostileInputTest PRIVATE nlohmann_json::nlohmann_json)

# Opening data in the viewer: drops, the Data panel, DICOM folders, overlays (under Xvfb); the
# overlays' test data needs render's Overlay.h.
volclip_add_test(ViewerOpenTest ViewerOpenTest.cpp CliRun.cpp)
add_dependencies(ViewerOpenTest volclip)
target_compile_definitions(ViewerOpenTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>"
    VOLCLIP_DICOM_TREE_SCRIPT="${PROJECT_SOURCE_DIR}/tests/support/make_dicom_tree.py")
target_link_libraries(ViewerOpenTest PRIVATE nlohmann_json::nlohmann_json volclip::render)
