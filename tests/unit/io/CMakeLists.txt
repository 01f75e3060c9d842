# The readers and writers (io), and VtkCrossReadTest.cpp: the files volclip writes (NIfTI, NRRD,
# STL, OBJ, PLY) read back with VTK's own readers.
volclip_add_test(IoTest
    NiftiTest.cpp
    MghTest.cpp
    NrrdTest.cpp
    MetaImageTest.cpp
    LabelTableTest.cpp
    VolumeTest.cpp
    PhantomTest.cpp
    PngTest.cpp
    BadInputTest.cpp
    MeshFileTest.cpp
    DicomTest.cpp
    DicomTreeTest.cpp
    DicomParserTest.cpp
    SlicerSegmentationTest.cpp
    MeshColourTest.cpp
    SurfaceTest.cpp
    VtkCrossReadTest.cpp
    LIBS volclip::io ZLIB::ZLIB volclip_test_dicom gdcmMSFF nlohmann_json::nlohmann_json
        VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::IOGeometry VTK::IOPLY)
# DicomTreeTest's trees: written by this script with Debian's pydicom.
target_compile_definitions(IoTest PRIVATE
    VOLCLIP_MAKE_DICOM_TREE="${PROJECT_SOURCE_DIR}/tests/support/make_dicom_tree.py"
    VOLCLIP_NIBABEL_SURFACES="${PROJECT_SOURCE_DIR}/tests/support/nibabel_surfaces.py")
