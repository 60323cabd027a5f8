# The Python module `shadediff` (docs/python.md), built beside the executable (build/cli) and
# installed where that Python looks for modules under the prefix (SHADEDIFF_PYTHON_INSTALL_DIR).
# Debian's python3 (with python3-numpy), not another one first on PATH; -DPython3_EXECUTABLE=... overrides.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

# The static libraries go into a shared object: position-independent code (core is shared already).
set_target_properties(raytracer raster compare pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)

# NO_EXTRAS: no LTO or strip step (the libraries are not LTO objects; the link stays quick).
pybind11_add_module(shadediff_python MODULE NO_EXTRAS shadediff_module.cpp)
set_target_properties(shadediff_python PROPERTIES
  OUTPUT_NAME shadediff
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/cli)
target_link_libraries(shadediff_python PRIVATE shadediff_warnings pipeline core raytracer raster compare)
# Debian's python3 reads PREFIX/lib/python3.N/dist-packages for PREFIX /usr/local (and /usr); other
# builds of Python read site-packages. Relative to the install prefix unless given absolute.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(_sd_site dist-packages)
else()
  set(_sd_site site-packages)
endif()
set(SHADEDIFF_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_sd_site}"
  CACHE STRING "Where `cmake --install` puts the Python module (relative: under the prefix)")
install(TARGETS shadediff_python LIBRARY DESTINATION ${SHADEDIFF_PYTHON_INSTALL_DIR})
# The installed module finds libshadediff_core.so in P/lib/shadediff by a path relative to its own
# folder (an absolute SHADEDIFF_PYTHON_INSTALL_DIR: relative to it under CMAKE_INSTALL_PREFIX as configured).
if(IS_ABSOLUTE "${SHADEDIFF_PYTHON_INSTALL_DIR}")
  file(RELATIVE_PATH _sd_core_rel "${SHADEDIFF_PYTHON_INSTALL_DIR}" "${CMAKE_INSTALL_PREFIX}/lib/shadediff")
else()
  file(RELATIVE_PATH _sd_core_rel "/prefix/${SHADEDIFF_PYTHON_INSTALL_DIR}" "/prefix/lib/shadediff")
endif()
# Built into build/cli beside the executable: one RPATH for both trees, as the CLI's (cli/CMakeLists.txt).
set_target_properties(shadediff_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_sd_core_rel};$ORIGIN/../lib"
  BUILD_WITH_INSTALL_RPATH ON)
