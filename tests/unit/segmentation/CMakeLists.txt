volclip_add_test(SegmentationTest
    SelectionTest.cpp
    ResampleTest.cpp
    TagVolumeTest.cpp
    MeshTest.cpp
    SurfaceTest.cpp
    DistanceFieldTest.cpp
    ShapeTest.cpp
    LIBS volclip::segmentation)
