add_executable(volclip
    main.cpp
    Scene.cpp
    OutputFiles.cpp
    ClipSetup.cpp
    TagSetup.cpp
    FadeSetup.cpp
    TfChoice.cpp
    Preset.cpp
    LabelOptions.cpp
    MeshCommand.cpp
    SegmentationBench.cpp
    VoxelizeCommand.cpp
    InfoCommand.cpp
    RenderCommand.cpp
    DemoCommand.cpp
    BenchCommand.cpp
    ViewCommand.cpp
    Viewer.cpp
    VtkPeer.cpp
)
target_link_libraries(volclip PRIVATE
    volclip::render volclip::reference volclip::segmentation volclip::io
    CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::GLFW ${VTK_LIBRARIES} volclip_warnings)
target_compile_definitions(volclip PRIVATE VOLCLIP_SOURCE_PRESETS="${PROJECT_SOURCE_DIR}/presets")
vtk_module_autoinit(TARGETS volclip MODULES ${VTK_LIBRARIES})
