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
# packet_shade.cpp's generic vectors (16 floats) pass between functions inlined into one another
# (GCC's -Wpsabi note concerns calls that never happen), and its lane-by-lane square roots
# vectorize only without errno.
# packet_hits.cpp without FMA contraction: its AVX-512 and AVX2 builds round as the one-by-one
# operations do (the same rays and surface points on every CPU).
set_source_files_properties(src/packet_shade.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi")
# analytic_packet.cpp likewise: its lanes are rt::intersectTorus bit for bit on every CPU.
set_source_files_properties(src/analytic_packet.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi;-ffp-contract=off")
set_source_files_properties(src/packet_hits.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi;-ffp-contract=off")
