# raster: the OpenGL 3.3 core rasterizer (headless EGL or a GLFW window), its GLSL shaders and the
# interactive viewer. The only library that links GL, EGL and GLFW.

# GLSL sources are embedded at build time: embed_shaders.cmake turns them into string literals in
# a generated .cpp, so the binary needs no files at run time and a shader edit triggers a rebuild.
set(shader_names shading.glsl surface.vert surface.frag display.vert display.frag user_interface.glsl)
set(shader_files "")
foreach(name IN LISTS shader_names)
  list(APPEND shader_files ${CMAKE_CURRENT_SOURCE_DIR}/src/shaders/${name})
endforeach()
set(shader_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/shader_sources.cpp)
string(REPLACE ";" "|" shader_arg "${shader_files}")
add_custom_command(
  OUTPUT ${shader_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${shader_cpp} -DINPUTS=${shader_arg}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${shader_files} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM)
# The literals are longer than the 4095 characters ISO C guarantees; GCC and Clang take them.
set_source_files_properties(${shader_cpp} PROPERTIES COMPILE_OPTIONS -Wno-overlength-strings)

find_package(X11 REQUIRED) # Xlib's IO error handler (viewer_display.cpp); GLFW itself links it

add_library(raster STATIC
  src/context.cpp
  src/renderer.cpp
  src/render.cpp
  src/viewer.cpp
  src/viewer_display.cpp
  src/viewer_keys.cpp
  src/tessellation.cpp
  src/viewer_input.cpp
  src/hud.cpp
  src/reference_worker.cpp
  src/compare_view.cpp
  src/wireframe.cpp
  src/gl_program.cpp
  ${shader_cpp}
)
target_include_directories(raster PUBLIC include PRIVATE src)
target_link_libraries(raster
  PUBLIC core
  PRIVATE shadediff_warnings PkgConfig::EPOXY OpenGL::EGL glfw X11::X11) # X11: the viewer's lost-display handler
