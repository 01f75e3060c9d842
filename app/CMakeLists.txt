# Everything but main(): the volclip binary, and the tests of the viewer session.
add_library(volclip_app STATIC
    SceneFlags.cpp
    OutputFiles.cpp
    LabelOptions.cpp
    MeshCommand.cpp
    SegmentationBench.cpp
    VoxelizeCommand.cpp
    ExportCommand.cpp
    InfoCommand.cpp
    RenderCommand.cpp
    DemoCommand.cpp
    BenchCommand.cpp
    ViewCommand.cpp
    Viewer.cpp
    ViewerSession.cpp
    ViewerPanels.cpp
    ViewerScript.cpp
    SliceView.cpp
    VtkPeer.cpp
)
target_include_directories(volclip_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(volclip_app
    PUBLIC volclip::scene volclip::render volclip::reference volclip::segmentation volclip::io
        CLI11::CLI11 nlohmann_json::nlohmann_json
    PRIVATE PkgConfig::GLFW PkgConfig::IMGUI PkgConfig::EPOXY ${VTK_LIBRARIES} volclip_warnings)
vtk_module_autoinit(TARGETS volclip_app MODULES ${VTK_LIBRARIES})

add_executable(volclip main.cpp)
target_link_libraries(volclip PRIVATE volclip_app volclip_warnings)
