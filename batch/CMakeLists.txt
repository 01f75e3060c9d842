# Cohorts (docs/cohorts.md): manifests and BIDS folders, shards, views, what a run records of each
# subject, and the HTML contact sheet. The rendering itself is `volclip batch`'s (app/cli), over
# the same scene library as `volclip render`, so that a cohort's pictures are render's.
add_library(volclip_batch
    src/Cohort.cpp
    src/Report.cpp
)
add_library(volclip::batch ALIAS volclip_batch)
target_include_directories(volclip_batch PUBLIC include)
target_compile_definitions(volclip_batch PRIVATE VOLCLIP_VERSION="${PROJECT_VERSION}")
target_link_libraries(volclip_batch
    PUBLIC volclip::scene volclip::segmentation volclip::io volclip::core
    PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
        volclip_warnings)
