add_library(compare STATIC src/placeholder.cpp)
target_include_directories(compare PUBLIC include)
target_link_libraries(compare PUBLIC core PRIVATE shadediff_warnings)
