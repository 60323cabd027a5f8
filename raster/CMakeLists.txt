add_library(raster STATIC src/placeholder.cpp)
target_include_directories(raster PUBLIC include)
target_link_libraries(raster PUBLIC core PRIVATE shadediff_warnings)
