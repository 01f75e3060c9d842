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
    SlicerSegmentationTest.cpp
    MeshColourTest.cpp
    LIBS volclip::io ZLIB::ZLIB volclip_test_dicom gdcmMSFF)

# The files volclip writes (NIfTI, NRRD, STL, OBJ, PLY) read back with VTK's own readers.
volclip_add_test(VtkCrossReadTest
    VtkCrossReadTest.cpp
    LIBS volclip::io VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::IOGeometry VTK::IOPLY)
