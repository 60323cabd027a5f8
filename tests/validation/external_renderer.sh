#!/usr/bin/env bash
# The hand-over suffices (docs/external.md): examples/external-renderer, which links none of our
# libraries, renders SCENE from `info --json` and `export` alone and must match `ray --shading
# phong` at the float-rounding level.
#   external_renderer.sh SHADEDIFF EXTERNAL_RENDERER SCENE WORKDIR
set -euo pipefail
shadediff=$1 external=$2 scene=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
"$shadediff" info "$scene" --json > "$work/scene.json"
"$shadediff" export "$scene" -o "$work/scene.obj"
"$shadediff" ray "$scene" --shading phong -o "$work/ref.exr"
"$external" "$work/scene.json" "$work/scene.obj" "$work/external.pfm"
# Every pixel, silhouettes included (the same triangles sampled at the same pixel centres).
"$shadediff" compare "$work/ref.exr" "$work/external.pfm" --fail-on 'max_abs > 1e-4' --fail-on 'rmse > 1e-4'
