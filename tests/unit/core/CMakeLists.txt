# The base library (no GL, nothing of volclip's other libraries): messages on one line, held
# warnings, the name tables, trimming and splitting text, parallelFor.
volclip_add_test(CoreTest NO_SUPPORT
    CoreTest.cpp
    LIBS volclip::core)
