# The CLI as users script it: the real binary, its exit codes, messages and files.
volclip_add_test(CliTest CliTest.cpp)
add_dependencies(CliTest volclip)
target_compile_definitions(CliTest PRIVATE VOLCLIP_BINARY="$<TARGET_FILE:volclip>"
    VOLCLIP_PRESETS_DIR="${PROJECT_SOURCE_DIR}/presets")
target_link_libraries(CliTest PRIVATE nlohmann_json::nlohmann_json)
