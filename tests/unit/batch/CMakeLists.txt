# Cohorts without GL: manifests, BIDS folders, shards, views, records and the HTML report.
volclip_add_test(BatchTest
    CohortTest.cpp
    ReportTest.cpp
    LIBS volclip::batch)
