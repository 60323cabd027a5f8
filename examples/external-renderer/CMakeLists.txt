# A renderer that uses none of shadediff's libraries (docs/external.md): only the C++ standard
# library and nlohmann/json. Built with the project so that CI can compare it with `ray`.
add_executable(external_renderer main.cpp)
target_link_libraries(external_renderer PRIVATE nlohmann_json::nlohmann_json)
