# raytracer: the Embree reference renderer (Embree scene, tiling, shading modes, AOVs).
# The only library that links Embree and TBB.
add_library(raytracer STATIC
  src/analytic.cpp
  src/analytic_packet.cpp
  src/embree_scene.cpp
  src/packet_hits.cpp
  src/packet_shade.cpp
  src/render.cpp
)
target_include_directories(raytracer PUBLIC include)
target_link_libraries(raytracer PUBLIC core embree PRIVATE shadediff_warnings TBB::tbb)
# The packet kernels (packet_shade.cpp, packet_hits.cpp, analytic_packet.cpp; packet_lanes.h):
# their generic vectors pass between functions inlined into one another (GCC's -Wpsabi note
# concerns calls that never happen); their lane-by-lane square roots vectorize only without errno;
# and without FMA contraction each width's build rounds as the others and as the one-by-one
# operations do (the same rays, surface points, torus roots and colours on every CPU).
set_source_files_properties(src/packet_shade.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi;-ffp-contract=off")
set_source_files_properties(src/analytic_packet.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi;-ffp-contract=off")
set_source_files_properties(src/packet_hits.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi;-ffp-contract=off")
