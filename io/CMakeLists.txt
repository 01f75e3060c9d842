add_library(volclip_io
    src/ReadLimits.cpp
    src/AtomicFile.cpp
    src/OutputFiles.cpp
    src/RawImage.cpp
    src/ReaderSupport.cpp
    src/NiftiReader.cpp
    src/NiftiWriter.cpp
    src/MghReader.cpp
    src/MghWriter.cpp
    src/NrrdReader.cpp
    src/MetaImageReader.cpp
    src/DicomParser.cpp
    src/DicomReader.cpp
    src/Volume.cpp
    src/LabelMap.cpp
    src/LabelTable.cpp
    src/Png.cpp
    src/Phantom.cpp
    src/MeshIo.cpp
    src/MeshReaders.cpp
    src/SurfaceReaders.cpp
    src/GiftiReader.cpp
    src/MeshWriters.cpp
    src/QuietOpenMesh.cpp
    src/NrrdWriter.cpp
    src/SlicerSegmentation.cpp
    src/Folders.cpp
)
add_library(volclip::io ALIAS volclip_io)

# GIfTI surfaces: nifticlib's GIfTI library (Debian libgiftiio-dev), which needs niftiio, znz and
# expat (scripts/packages.sh installs them).
find_path(GIFTI_INCLUDE_DIR gifti_io.h PATH_SUFFIXES gifti)
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti)
find_library(GIFTI_LIBRARY giftiio)
find_library(NIFTIIO_LIBRARY niftiio)
find_library(ZNZ_LIBRARY znz)
find_package(EXPAT QUIET)
if(NOT GIFTI_INCLUDE_DIR OR NOT NIFTI_INCLUDE_DIR OR NOT GIFTI_LIBRARY OR NOT NIFTIIO_LIBRARY
        OR NOT ZNZ_LIBRARY OR NOT EXPAT_FOUND)
    message(FATAL_ERROR "GIfTI library not found: install the Debian package libgiftiio-dev "
        "(with libnifti-dev and libexpat1-dev), e.g. scripts/setup.sh")
endif()
set_source_files_properties(src/Folders.cpp PROPERTIES
    COMPILE_DEFINITIONS VOLCLIP_SOURCE_PRESETS="${PROJECT_SOURCE_DIR}/presets")
# JPEG 2000 pixel data: OpenJPEG (libopenjp2-7-dev, which libgdcm-dev depends on), called
# directly rather than through GDCM's wrapper (DicomReader.cpp says why).
pkg_check_modules(OPENJPEG REQUIRED IMPORTED_TARGET libopenjp2)
target_include_directories(volclip_io PUBLIC include PRIVATE src)
target_link_libraries(volclip_io
    PUBLIC volclip::core glm::glm
    PRIVATE volclip_warnings ZLIB::ZLIB opencv_core opencv_imgcodecs OpenMeshCore gdcmMSFF
        PkgConfig::OPENJPEG
        ${GIFTI_LIBRARY} ${NIFTIIO_LIBRARY} ${ZNZ_LIBRARY} EXPAT::EXPAT)
target_include_directories(volclip_io SYSTEM PRIVATE ${GIFTI_INCLUDE_DIR} ${NIFTI_INCLUDE_DIR})
