#!/usr/bin/env bash
# Set-up for a fresh Debian 12 machine, then one job:
#   bash scripts/setup.sh demo   install what is missing, build (Release), run the main job on
#                                scenes/default.json and say where the report is
#   bash scripts/setup.sh test   the same set-up, then the whole test suite with ctest
# Root installs missing Debian packages with apt-get; anyone else gets the one sudo line to run.
set -euo pipefail
mode=${1:-demo}
case "$mode" in demo|test|build) ;; *) echo "usage: bash scripts/setup.sh demo|test|build" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"

# What building shadediff and running the demo need (the tests, benchmarks and Python module are
# not built for the demo).
packages=(
  # toolchain
  g++ cmake ninja-build pkg-config
  # libraries (find_package / pkg-config) and the GL drivers the headless demo renders with
  libembree-dev libglm-dev libopenimageio-dev libtbb-dev libglfw3-dev libepoxy-dev
  libegl-dev libegl-mesa0 libx11-dev libgl1-mesa-dri libtinyobjloader-dev libtinygltf-dev nlohmann-json3-dev libcli11-dev
)
# The rest, for `test` and `build` (the whole suite, the hardening checks CI runs after it).
[ "$mode" = demo ] || packages+=(
  git libgtest-dev libbenchmark-dev
  # tests: headless GL under Xvfb, OBJ test models, metric validation, report check in a browser
  xvfb xauth assimp-testmodels python3 python3-numpy python3-skimage python3-jsonschema chromium
  chromium-driver python3-selenium zlib1g-dev
  # hardening (fuzzers, sanitizers) and benchmarks against other tools
  clang-14 libclang-rt-14-dev openimageio-tools embree-tools hyperfine
  # tests/cluster: a single-node Slurm (with munge) and GNU parallel run the bench recipes
  slurm-wlm slurmctld slurmd slurm-client munge parallel python3-yaml
  # the Python module (docs/python.md), its tests and the PyOpenGL examples
  pybind11-dev python3-dev python3-pytest python3-opengl python3-pil
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "setup: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "setup: missing Debian packages; run this, then this script again:" >&2
    echo "sudo apt-get install -y ${missing[*]}" >&2
    exit 3
  fi
fi

build=${SHADEDIFF_BUILD_DIR:-build}
jobs=$(nproc)
# CMakePresets.json: `release` (Release, into build/), `ci` the same with warnings as errors.
preset=release
[ "${CI:-}" = "true" ] && preset=ci
cmake_args=(--preset "$preset" -B "$build")
[ "$mode" = demo ] && cmake_args+=(-DSHADEDIFF_BUILD_TESTS=OFF -DSHADEDIFF_BUILD_BENCH=OFF -DSHADEDIFF_BUILD_PYTHON=OFF)
[ "$mode" = demo ] || cmake_args+=(-DSHADEDIFF_BUILD_TESTS=ON -DSHADEDIFF_BUILD_BENCH=ON -DSHADEDIFF_BUILD_PYTHON=ON)
cmake "${cmake_args[@]}" >/dev/null
cmake --build "$build" -j "$jobs"
[ "$mode" = demo ] || echo "setup: the Python module: PYTHONPATH=$(cd "$build" && pwd)/cli python3 -c 'import shadediff' (docs/python.md)" >&2

case "$mode" in
  demo)
    "$build/cli/shadediff" diff scenes/default.json --out out/default
    echo "setup: report written to $here/out/default/report.html"
    ;;
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 600
    ;;
  build) ;;
esac
