# raytracer: the Embree reference renderer (Embree scene, tiling, shading modes, AOVs).
# The only library that links Embree and TBB.
add_library(raytracer STATIC
  src/analytic.cpp
  src/embree_scene.cpp
  src/render.cpp
)
target_include_directories(raytracer PUBLIC include)
target_link_libraries(raytracer PUBLIC core embree PRIVATE shadediff_warnings TBB::tbb)
