# The front ends over the libraries: the command line (cli/), the interactive viewer (viewer/),
# the benchmarks (bench/, the only target that links VTK's rendering), and what only they share
# (common/: timing, JSON files, annotations).
add_library(volclip_app_common INTERFACE)
target_include_directories(volclip_app_common INTERFACE common)
target_link_libraries(volclip_app_common INTERFACE volclip::io nlohmann_json::nlohmann_json)

# The annotations of 3D views and annotated screenshots (Dear ImGui's drawing, rasterised on the
# CPU for pictures), for the viewer and `render --annotate`.
add_library(volclip_annotation STATIC common/Annotation.cpp)
target_include_directories(volclip_annotation PUBLIC common)
target_link_libraries(volclip_annotation
    PUBLIC volclip::scene volclip::render volclip::io PkgConfig::IMGUI nlohmann_json::nlohmann_json
    PRIVATE volclip_warnings)

add_library(volclip_viewer STATIC
    viewer/Viewer.cpp
    viewer/BuildWorker.cpp
    viewer/ViewerSession.cpp
    viewer/ViewerPanels.cpp
    viewer/ViewerScript.cpp
    viewer/SliceView.cpp
    viewer/OpenData.cpp
    viewer/DataPanel.cpp
    viewer/InputQueue.cpp
    viewer/ViewRenderer.cpp
    viewer/ViewLayout.cpp
    viewer/ClipHandles.cpp
    viewer/MoviePanel.cpp
    viewer/MovieExport.cpp
)
target_include_directories(volclip_viewer PUBLIC viewer)
target_link_libraries(volclip_viewer
    PUBLIC volclip_app_common volclip_annotation volclip::movie volclip::scene volclip::render
        volclip::reference
    PRIVATE PkgConfig::GLFW PkgConfig::IMGUI PkgConfig::EPOXY volclip_warnings)

# The commands and the flags they map onto a SceneSpec.
add_library(volclip_cli STATIC
    cli/SceneFlags.cpp
    cli/LabelOptions.cpp
    cli/InfoCommand.cpp
    cli/RenderCommand.cpp
    cli/MeshCommand.cpp
    cli/VoxelizeCommand.cpp
    cli/ExportCommand.cpp
    cli/MovieCommand.cpp
    cli/ProgressBar.cpp
    cli/Interrupt.cpp
    cli/BatchCommand.cpp
)
target_include_directories(volclip_cli PUBLIC cli)
target_link_libraries(volclip_cli
    PUBLIC volclip_app_common volclip_annotation volclip::movie volclip::batch volclip::scene_gpu volclip::scene
        volclip::render volclip::reference volclip::segmentation volclip::io CLI11::CLI11 nlohmann_json::nlohmann_json
    PRIVATE volclip_warnings)

# The commands that open the viewer (view, and demo with a display): apart from volclip_viewer,
# which knows no command line, and from volclip_cli, which knows no viewer.
add_library(volclip_view_commands STATIC
    viewer/ViewCommand.cpp
    viewer/DemoCommand.cpp
)
target_link_libraries(volclip_view_commands
    PUBLIC volclip_cli volclip_viewer
    PRIVATE volclip_warnings)

set(vtkRendering VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingVolume
    VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle VTK::CommonCore VTK::CommonDataModel)
add_library(volclip_bench STATIC
    bench/BenchCommand.cpp
    bench/SegmentationBench.cpp
    bench/DicomScanBench.cpp
    bench/ViewerBench.cpp
    bench/VtkPeer.cpp
)
target_include_directories(volclip_bench PUBLIC bench)
target_link_libraries(volclip_bench
    PUBLIC volclip_cli
    PRIVATE ${vtkRendering} PkgConfig::EPOXY volclip_warnings)
vtk_module_autoinit(TARGETS volclip_bench MODULES ${vtkRendering})

add_executable(volclip cli/main.cpp)
target_link_libraries(volclip PRIVATE volclip_cli volclip_view_commands volclip_bench volclip_warnings)
target_compile_definitions(volclip PRIVATE VOLCLIP_VERSION="${PROJECT_VERSION}")
