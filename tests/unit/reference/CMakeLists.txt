# The CPU reference renderer (render/reference) on its own, without GL: what a pixel's ray picks.
volclip_add_test(ReferenceTest
    ReferencePickTest.cpp
    LIBS volclip::reference)
