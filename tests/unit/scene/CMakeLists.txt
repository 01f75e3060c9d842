# The scene model without GL: name tables, specs <-> presets, building, progress, cancellation,
# merging label maps.
volclip_add_test(SceneTest
    MoreLabelsTest.cpp
    NamesTest.cpp
    PresetSpecTest.cpp
    SceneBuilderTest.cpp
    SpecLayerTest.cpp
    LIBS volclip::scene nlohmann_json::nlohmann_json)
