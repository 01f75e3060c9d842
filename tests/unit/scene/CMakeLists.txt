# The scene model without GL: name tables, presets, specs <-> presets, building, progress,
# cancellation, merging label maps.
volclip_add_test(SceneTest
    MoreLabelsTest.cpp
    MovieTest.cpp
    OverlayTest.cpp
    NamesTest.cpp
    PresetTest.cpp
    PresetSpecTest.cpp
    PortablePresetTest.cpp
    SceneBuilderTest.cpp
    SpecLayerTest.cpp
    LIBS volclip::scene nlohmann_json::nlohmann_json)
