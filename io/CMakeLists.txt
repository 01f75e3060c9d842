add_library(volclip_io
    src/Error.cpp
    src/AtomicFile.cpp
    src/RawImage.cpp
    src/ReaderSupport.cpp
    src/NiftiReader.cpp
    src/NiftiWriter.cpp
    src/NrrdReader.cpp
    src/MetaImageReader.cpp
    src/DicomReader.cpp
    src/Volume.cpp
    src/LabelMap.cpp
    src/LabelTable.cpp
    src/Png.cpp
    src/Phantom.cpp
    src/MeshIo.cpp
    src/MeshReaders.cpp
    src/MeshWriters.cpp
    src/QuietOpenMesh.cpp
    src/NrrdWriter.cpp
    src/SlicerSegmentation.cpp
    src/Folders.cpp
)
add_library(volclip::io ALIAS volclip_io)
set_source_files_properties(src/Folders.cpp PROPERTIES
    COMPILE_DEFINITIONS VOLCLIP_SOURCE_PRESETS="${PROJECT_SOURCE_DIR}/presets")
target_include_directories(volclip_io PUBLIC include PRIVATE src)
target_link_libraries(volclip_io
    PUBLIC glm::glm
    PRIVATE volclip_warnings ZLIB::ZLIB opencv_core opencv_imgcodecs OpenMeshCore gdcmMSFF)
