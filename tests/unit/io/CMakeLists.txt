volclip_add_test(IoTest
    NiftiTest.cpp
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
    SlicerSegmentationTest.cpp
    MeshColourTest.cpp
    LIBS volclip::io ZLIB::ZLIB volclip_test_dicom gdcmMSFF)
# DicomTreeTest's trees: written by this script with Debian's pydicom.
target_compile_definitions(IoTest PRIVATE
    VOLCLIP_MAKE_DICOM_TREE="${PROJECT_SOURCE_DIR}/tests/support/make_dicom_tree.py")

# The files volclip writes (NIfTI, NRRD, STL, OBJ, PLY) read back with VTK's own readers.
volclip_add_test(VtkCrossReadTest
    VtkCrossReadTest.cpp
    LIBS volclip::io VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::IOGeometry VTK::IOPLY)
