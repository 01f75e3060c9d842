# Label maps -> clip meshes, clip fields and tag volumes (no GL).
add_library(volclip_segmentation
    src/LabelSelection.cpp
    src/Resample.cpp
    src/Mask.cpp
    src/TagVolume.cpp
    src/Surface.cpp
    src/MeshCheck.cpp
    src/DistanceFromMesh.cpp
    src/DistanceFromMask.cpp
    src/ClipField.cpp
    src/Shape.cpp
    src/SurfaceLabels.cpp
)
add_library(volclip::segmentation ALIAS volclip_segmentation)
target_include_directories(volclip_segmentation PUBLIC include PRIVATE src)
target_link_libraries(volclip_segmentation
    PUBLIC volclip::io
    PRIVATE volclip_warnings Threads::Threads OpenMeshCore OpenMeshTools
        VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore VTK::FiltersGeneral)
