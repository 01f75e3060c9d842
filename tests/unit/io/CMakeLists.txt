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
