cmake_minimum_required(VERSION 3.25)
project(shadediff VERSION 0.1.0 LANGUAGES CXX)

# shadediff: an Embree reference ray caster and an OpenGL rasterizer that render the same scene
# with the same local shading model, and a comparator that measures where they differ.
# Dependencies point one way: cli -> pipeline -> {raytracer, raster, compare} -> core (cli also calls
# raytracer, raster and compare directly for ray, raster, compare and view; docs/architecture.md).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHADEDIFF_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SHADEDIFF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SHADEDIFF_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SHADEDIFF_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(SHADEDIFF_BUILD_PYTHON "Build the Python module (pybind11, docs/python.md)" ON)
set(SHADEDIFF_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(SHADEDIFF_SANITIZE_QUICK "Build the tests, the CLI and the pipeline at -O0 (the asan preset: compile time)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ShadediffDeps)

# Warnings for our own targets only (never for imported ones).
add_library(shadediff_warnings INTERFACE)
target_compile_options(shadediff_warnings INTERFACE -Wall -Wextra -Wpedantic -Wimplicit-fallthrough)
# Always an error, WERROR or not: a value added to an enum (a light type, a shape) must be handled
# by every switch over it (core/shading.h, lightTypeIndex).
target_compile_options(shadediff_warnings INTERFACE -Werror=switch)
if(SHADEDIFF_WERROR)
  target_compile_options(shadediff_warnings INTERFACE -Werror)
endif()
# Sanitizers (the asan and fuzz presets) on their own target: core links it PUBLIC, so every library,
# executable, test and fuzzer built on core is instrumented and linked with the runtime.
add_library(shadediff_sanitize INTERFACE)
if(SHADEDIFF_SANITIZE)
  target_compile_options(shadediff_sanitize INTERFACE -fsanitize=${SHADEDIFF_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(shadediff_sanitize INTERFACE -fsanitize=${SHADEDIFF_SANITIZE})
endif()

# Under the sanitizers (CI's asan preset) compiling is most of the time: SHADEDIFF_SANITIZE_QUICK
# builds the code whose speed the suite does not feel, the tests, the command line and the
# pipeline's orchestration, at -O0 (40% less compile time there); the libraries that render and
# compare keep the preset's -O1. Those targets link shadediff_quick PRIVATE.
add_library(shadediff_quick INTERFACE)
if(SHADEDIFF_SANITIZE_QUICK)
  target_compile_options(shadediff_quick INTERFACE -O0)
endif()

if(SHADEDIFF_FUZZ)
  # Under a fuzzer, stderr carries the fuzzer's and the sanitizers' reports: it is never silenced
  # (core/src/quiet_stderr.h), or a crash inside an image read would leave an input and no report.
  add_compile_definitions(SHADEDIFF_KEEP_STDERR)
endif()
add_subdirectory(core)
add_subdirectory(raytracer)
add_subdirectory(raster)
add_subdirectory(compare)
add_subdirectory(pipeline)
add_subdirectory(cli)
# `cmake --install build --prefix P` puts P/bin/shadediff, P/lib/shadediff/libshadediff_{core,image}.so (the Python module: python/CMakeLists.txt); the
# default bench suite and the scenes it reads go to P/share/shadediff, where `bench` looks for them
# (pipeline/src/bench_suite.cpp, defaultSuiteFile). bench/scenes/texture-photo.json reads
# ../../scenes/textures, so the two folders keep their places relative to each other.
# The shared core and its image module go to P/lib/shadediff (core loads the module from its own
# folder; the executable and the Python module find core there by a relative RPATH).
install(TARGETS shadediff RUNTIME DESTINATION bin)
if(NOT SHADEDIFF_FUZZ) # fuzzing builds link core and the image code statically (core/CMakeLists.txt)
  install(TARGETS shadediff_core shadediff_image LIBRARY DESTINATION lib/shadediff)
endif()
install(FILES bench/accuracy.json DESTINATION share/shadediff/bench)
install(DIRECTORY bench/scenes DESTINATION share/shadediff/bench)
install(DIRECTORY scenes/ DESTINATION share/shadediff/scenes PATTERN tools EXCLUDE)
if(SHADEDIFF_BUILD_PYTHON)
  add_subdirectory(python) # the module `shadediff`, beside the executable
endif()
add_subdirectory(examples/external-renderer) # uses none of the libraries above (docs/external.md)

if(SHADEDIFF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SHADEDIFF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SHADEDIFF_FUZZ)
  add_subdirectory(fuzz)
endif()
