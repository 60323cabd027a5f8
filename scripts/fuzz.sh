#!/usr/bin/env bash
# Runs each libFuzzer target for a set time (docs/hardening.md).
#   scripts/fuzz.sh [-t SECONDS] [--ci] [--no-build] [TARGET...]
# --ci: what CI runs, reproducible: a fresh corpus from the seeds, seed 1, a fixed number of inputs
# per target (about 30 s each on 2 cores) instead of a time; the same inputs on every machine.
# TARGET: fuzz_scene, fuzz_obj, fuzz_image, fuzz_bench (default: all four, one after the other).
# Builds the `fuzz` preset (clang-14) into build-fuzz/ first unless --no-build. The working corpus
# is build-fuzz/corpus/TARGET, seeded from fuzz/corpus/TARGET, the scenes in scenes/, the test inputs
# in tests/data and tests/bad/files, and Debian's assimp-testmodels (/usr/share/assimp/models/OBJ).
# Crashes, leaks, timeouts and out-of-memory inputs land in build-fuzz/artifacts/TARGET/; the script
# exits 1 when a target found one. Turn each into a test before fixing it: a tests/bad/ case (input
# in tests/bad/files, a line in cases.txt) and the raw input in fuzz/corpus/TARGET/regress_*.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=60
build=1
ci=0
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    -t) seconds=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    --ci) ci=1; shift ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    fuzz_scene|fuzz_obj|fuzz_image|fuzz_bench) targets+=("$1"); shift ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_scene fuzz_obj fuzz_image fuzz_bench)
bdir="$root/build-fuzz"

if [ $build = 1 ]; then
  (cd "$root" && cmake --preset fuzz >/dev/null && cmake --build --preset fuzz)
fi

# Packs a main file and its companions into the "%%file NAME" format of fuzz/fuzz_files.h.
pack() { # out main [name file]...
  local out=$1 main=$2; shift 2
  { cat "$main"; while [ $# -gt 1 ]; do printf '\n%%%%file %s\n' "$1"; cat "$2"; shift 2; done; } > "$out"
}

seed_corpus() { # target dir
  local t=$1 dir=$2 f
  mkdir -p "$dir"
  cp "$root/fuzz/corpus/${t#fuzz_}/"* "$dir/" 2>/dev/null || true
  case "$t" in
    fuzz_scene)
      for f in "$root"/scenes/*.json "$root"/tests/bad/files/*.json; do
        [ -f "$f" ] && [ "$(stat -c %s "$f")" -lt 65536 ] || continue
        cp "$f" "$dir/seed_$(basename "$f")"
      done ;;
    fuzz_obj)
      for f in /usr/share/assimp/models/OBJ/*.obj "$root"/scenes/*/*.obj "$root"/tests/data/obj/*.obj \
               "$root"/tests/bad/files/*.obj; do
        [ -f "$f" ] && [ "$(stat -c %s "$f")" -lt 65536 ] || continue
        # Bring the MTL files it names along, so the material path is fuzzed too.
        local args=() m
        for m in $(sed -n 's/^[[:space:]]*mtllib[[:space:]]\+\([^[:space:]]*\).*/\1/p' "$f" | tr -d '\r'); do
          [ -f "$(dirname "$f")/$m" ] && args+=("$m" "$(dirname "$f")/$m")
        done
        pack "$dir/seed_$(basename "$f").txt" "$f" "${args[@]}"
      done ;;
    fuzz_image)
      # The first byte picks the extension (fuzz/fuzz_image.cpp): 0 png, 1 exr, 2 jpg, 3 tif.
      for f in "$root"/tests/bad/files/*.png "$root"/tests/bad/files/*.exr "$root"/scenes/*/*.png \
               /usr/share/assimp/models/OBJ/*.jpg; do
        [ -f "$f" ] && [ "$(stat -c %s "$f")" -lt 65536 ] || continue
        case "$f" in *.png) b='\x00' ;; *.exr) b='\x01' ;; *.jpg) b='\x02' ;; *) continue ;; esac
        { printf "$b"; cat "$f"; } > "$dir/seed_$(basename "$f")"
      done ;;
    fuzz_bench)
      # Each suite with the base scenes it names (relative to the suite's folder).
      for f in "$root"/bench/*.json; do
        [ -f "$f" ] && [ "$(stat -c %s "$f")" -lt 65536 ] || continue
        local args=() s
        for s in $(sed -n 's/.*"scene"[[:space:]]*:[[:space:]]*"\([^"]*\)".*/\1/p' "$f" | sort -u); do
          [ -f "$(dirname "$f")/$s" ] && args+=("$s" "$(dirname "$f")/$s")
        done
        pack "$dir/seed_$(basename "$f").txt" "$f" "${args[@]}"
      done ;;
  esac
  # A glob matching nothing leaves the last test false; under set -e that must not end the script.
  return 0
}

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/sanitizers/ubsan.supp}"
found=0
# Inputs per target in --ci mode: about 30 s each at the rates measured on CI's 2 cores.
ci_runs() {
  case "$1" in fuzz_scene) echo 40000 ;; fuzz_obj) echo 20000 ;; fuzz_image) echo 1000 ;; fuzz_bench) echo 15000 ;; esac
}
for t in "${targets[@]}"; do
  corpus="$bdir/corpus/$t"
  artifacts="$bdir/artifacts/$t"
  budget=(-max_total_time="$seconds")
  if [ $ci = 1 ]; then
    corpus="$bdir/ci-corpus/$t"
    rm -rf "$corpus"
    budget=(-seed=1 -runs="$(ci_runs "$t")")
  fi
  seed_corpus "$t" "$corpus"
  mkdir -p "$artifacts"
  echo "== $t: ${budget[*]}, corpus $(ls "$corpus" | wc -l) files"
  # -timeout: one input taking over 10 s is a hang. -malloc_limit_mb: one allocation past 4400 MiB
  # is a missing limit check (the largest legal image, 16384^2 RGBA float, is 4 GiB; a header may
  # claim that much before its data turn out to be missing, which is allowed).
  # OIIO and libpng print their own warnings; only the fuzzer's report matters, so keep a log.
  if ! "$bdir/fuzz/$t" "${budget[@]}" -timeout=10 -rss_limit_mb=6144 -malloc_limit_mb=4400 \
        -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" > "$bdir/$t.log" 2>&1; then
    found=1
    echo "$t: FOUND A PROBLEM (log $bdir/$t.log, inputs in $artifacts):"
    grep -E "ERROR|SUMMARY|Test unit written" "$bdir/$t.log" | head -5
  fi
  grep -E "^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|slowest_unit_time_sec)" "$bdir/$t.log" | tr '\n' ' '; echo
done
exit $found
