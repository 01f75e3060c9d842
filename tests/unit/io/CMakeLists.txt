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
    SlicerSegmentationTest.cpp
    MeshColourTest.cpp
    LIBS volclip::io ZLIB::ZLIB)
