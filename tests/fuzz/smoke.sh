#!/usr/bin/env bash
# A short, repeatable run of every libFuzzer harness: what CI does with them.
#
#   tests/fuzz/smoke.sh [BUILD_DIR] [RUNS]
#
# Configures BUILD_DIR (default build-fuzz, a new directory or an earlier
# one of this script's) with clang and -DPOISE_FUZZ=ON, builds every harness
# and their seed folders, then runs each harness for RUNS inputs (default
# 200000, about 2 min in all on 2 cores) from its seeds with a fixed seed
# (-seed=1): the same binary repeats its run, but another checkout builds
# another binary (its paths are compiled in, so its coverage counters move)
# and walks elsewhere. A finding is a real one to fix; a clean run proves only
# that walk. New
# inputs go to a scratch corpus under BUILD_DIR, never into
# tests/fuzz/regressions (libFuzzer writes into the first folder it is
# given). Exits non-zero when a harness fails to build or reports a finding
# (the crash file is left in BUILD_DIR/tests/fuzz/findings/ and its name
# printed). Long searches: docs/hardening.md.
set -uo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-build-fuzz}
runs=${2:-200000}
case $runs in '' | *[!0-9]*) echo "smoke.sh: RUNS must be a count of inputs, got '$runs'" >&2; exit 2 ;; esac
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
# Never reconfigure an ordinary build: its compiler is fixed in its cache.
if [ -f "$build/CMakeCache.txt" ] && ! grep -q '^POISE_FUZZ:BOOL=ON' "$build/CMakeCache.txt"; then
    echo "smoke.sh: $build is a build without POISE_FUZZ; give a new directory" >&2
    exit 2
fi
data=${POISE_SHARED_DATA:-$src/../shared/data}
json=(rig layout scene shape_set shape_params rigmap canonical_bvh edit)
capture=(tracks board)
targets=(fuzz_bvh fuzz_bvh_seeds fuzz_json_seeds fuzz_capture_seeds)
for n in "${json[@]}" "${capture[@]}"; do targets+=("fuzz_$n"); done

CC=clang CXX=clang++ cmake -S "$src" -B "$build" -DPOISE_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DPOISE_SHARED_DATA="$data" >/dev/null || { echo "smoke.sh: configure failed" >&2; exit 1; }
if ! cmake --build "$build" -j "${POISE_JOBS:-$(nproc)}" --target "${targets[@]}" \
    >"$build/smoke-build.log" 2>&1; then
    tail -n 40 "$build/smoke-build.log"
    echo "smoke.sh: the fuzz build failed (all of it in $build/smoke-build.log)" >&2
    exit 1
fi

f="$build/tests/fuzz"
# A harness added to tests/fuzz/CMakeLists.txt and not to the lists above
# would go unfuzzed here: refuse.
for t in $(cmake --build "$build" --target help | sed -n 's/^\.\.\. \(fuzz_[a-z_]*\)$/\1/p'); do
    case " ${targets[*]} " in *" $t "*) ;; *)
        echo "smoke.sh: $t is a target of tests/fuzz/CMakeLists.txt but not in this script's lists" >&2
        exit 1 ;;
    esac
done
rm -rf "$f/scratch" "$f/findings"
mkdir -p "$f/findings"
failed=()
fuzz() { # name dictionary seed-folder
    local name=$1 dict=$2 seeds=$3
    mkdir -p "$f/scratch/$name"
    local log="$f/findings/$name.log" t=$SECONDS
    if "$f/fuzz_$name" -seed=1 -runs="$runs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        ${dict:+-dict="$dict"} -artifact_prefix="$f/findings/$name-" \
        "$f/scratch/$name" "$seeds" >"$log" 2>&1; then
        printf 'fuzz_%-14s %6d runs from %4d seeds, %3d s: no finding\n' "$name" "$runs" \
            "$(ls "$seeds" | wc -l)" $((SECONDS - t))
    else
        printf 'fuzz_%-14s FINDING or failure after %d s; the last lines of %s:\n' "$name" \
            $((SECONDS - t)) "$log"
        tail -n 25 "$log"
        ls "$f/findings/$name-"* 2>/dev/null
        failed+=("fuzz_$name")
    fi
}
fuzz bvh "$src/tests/fuzz/bvh.dict" "$f/seeds"
for n in "${json[@]}"; do fuzz "$n" "$src/tests/fuzz/json.dict" "$f/seeds-json/$n"; done
for n in "${capture[@]}"; do fuzz "$n" "" "$f/seeds-capture/$n"; done
if [ ${#failed[@]} -gt 0 ]; then
    echo "smoke.sh: ${failed[*]} failed (inputs in $f/findings/)"
    exit 1
fi
echo "smoke.sh: all $((${#json[@]} + ${#capture[@]} + 1)) harnesses ran $runs inputs each without a finding"
