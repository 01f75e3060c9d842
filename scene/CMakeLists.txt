# The scene model: typed specs, presets, and building a scene from files (no command line, no GL).
add_library(volclip_scene
    src/Text.cpp
    src/Scene.cpp
    src/Overlays.cpp
    src/Preset.cpp
    src/Movie.cpp
    src/LabelSelection.cpp
    src/ImageInfo.cpp
    src/StandardViews.cpp
)
add_library(volclip::scene ALIAS volclip_scene)
target_include_directories(volclip_scene PUBLIC include)
# nlohmann JSON is private: the public headers give presets and `info --json` as text.
target_link_libraries(volclip_scene
    PUBLIC volclip::render_core volclip::segmentation volclip::io
    PRIVATE nlohmann_json::nlohmann_json volclip_warnings)

add_subdirectory(gpu)
