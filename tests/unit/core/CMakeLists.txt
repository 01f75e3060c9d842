# The base library (no GL, nothing of volclip's other libraries): messages on one line, held
# warnings, the name tables, parallelFor.
volclip_add_test(CoreTest NO_SUPPORT
    CoreTest.cpp
    LIBS volclip::core)
