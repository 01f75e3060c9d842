# The base library every other one uses, and that uses none of them: errors and VOLCLIP_CHECK,
# one-line messages and warnings, the tables of names users write for enum values, trimming and
# splitting text, and parallelFor.
add_library(volclip_core
    src/Error.cpp
    src/Message.cpp
    src/Text.cpp
)
add_library(volclip::core ALIAS volclip_core)
target_include_directories(volclip_core PUBLIC include)
target_link_libraries(volclip_core PUBLIC Threads::Threads PRIVATE volclip_warnings)
