# The scene model without GL: name tables, specs <-> presets, building, progress, cancellation.
volclip_add_test(SceneTest
    NamesTest.cpp
    PresetSpecTest.cpp
    SceneBuilderTest.cpp
    LIBS volclip::scene)
