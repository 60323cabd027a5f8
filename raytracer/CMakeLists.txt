add_library(raytracer STATIC src/placeholder.cpp)
target_include_directories(raytracer PUBLIC include)
target_link_libraries(raytracer PUBLIC core PRIVATE shadediff_warnings)
