# The shadediff executable: argument parsing and dispatch only.
add_executable(shadediff
  main.cpp
  cmd_info.cpp
  cmd_ray.cpp
  cmd_raster.cpp
  cmd_view.cpp
  cmd_compare.cpp
  cmd_diff.cpp
  cmd_bench.cpp
  cmd_export.cpp
  large_pages.cpp
)
target_include_directories(shadediff PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(shadediff PRIVATE shadediff_warnings shadediff_quick pipeline core raytracer raster compare CLI11::CLI11 TBB::tbb)
# Installed as P/bin/shadediff beside P/lib/shadediff/libshadediff_core.so (the root CMakeLists.txt).
# One RPATH for the build tree (build/cli/../lib) and the install: CMake then never rewrites it at
# install time, and never pads the build one with empty entries (":", which the loader reads as
# the current folder) to make room for that rewrite.
set_target_properties(shadediff PROPERTIES INSTALL_RPATH "$ORIGIN/../lib/shadediff;$ORIGIN/../lib"
  BUILD_WITH_INSTALL_RPATH ON)
