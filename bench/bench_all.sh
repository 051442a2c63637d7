#!/bin/sh
# bench_all.sh BENCH_DIR POISE_BIN DATA_DIR WORK_DIR
# Runs every benchmark program that exists in BENCH_DIR and prints one table
# (`cmake --build build --target bench`). Figures are what each program reports
# (see its header comment); a program that is not built shows "n/a", one that
# fails "failed" (its output is kept in WORK_DIR/<program>.log). Inputs: the CMU
# 131_01 clip from DATA_DIR for fit and restyle, a 30-frame studio4 capture made
# with POISE_BIN synth for track, the whole studio4 capture at 10 frames/s for
# fit --tracks (bench/fit_tracks_studio4.sh). Threads = nproc.
set -u
bench=$1 poise=$2 data=$3 work=$4
mkdir -p "$work"
cores=$(nproc)
load=$(cut -d' ' -f1-3 /proc/loadavg)
clip=$data/cmu-bvh11/resources/scaled_131_01.bvh
rows=""
row() { rows="$rows$(printf '| %-34s | %12s | %-22s |' "$1" "$2" "$3")
"; }

# run NAME ARGS...: output in $work/NAME.log; returns 2 if not built, 1 if failed
run() {
    name=$1
    shift
    [ -x "$bench/$name" ] || return 2
    "$bench/$name" "$@" > "$work/$name.log" 2>&1 || return 1
    return 0
}
# status -> figure or n/a / failed
fig() { case $1 in 0) echo "$2" ;; 2) echo "n/a" ;; *) echo "failed" ;; esac; }

run bench_solver 1000; s=$?
log=$work/bench_solver.log
row "solver, no target (median)" "$(fig $s "$(grep -m1 '^| no target' "$log" 2>/dev/null | cut -d'|' -f4 | tr -d ' ')")" "us CPU per solve"
row "solver, one wrist (median)" "$(fig $s "$(grep -m1 '^| one wrist' "$log" 2>/dev/null | cut -d'|' -f4 | tr -d ' ')")" "us CPU per solve"

run bench_restyle "$clip" "$cores"; s=$?
last=$(grep 'frames/s; posture' "$work/bench_restyle.log" 2>/dev/null | tail -n 1)
row "restyle, posture layer" "$(fig $s "$(echo "$last" | sed -n 's/.*posture -0.8 \([0-9.]*\) frames.*/\1/p')")" "frames/s, $cores threads"
row "restyle, posture + reach + gaze" "$(fig $s "$(echo "$last" | sed -n 's/.*gaze \([0-9.]*\) frames.*/\1/p')")" "frames/s, $cores threads"

run bench_fit "$clip" "$cores" 1; s=$?
row "fit, clip refit (CMU 131_01)" "$(fig $s "$(sed -n 's/.*), \([0-9.]*\) frames\/s;.*/\1/p' "$work/bench_fit.log" 2>/dev/null | head -n 1)")" "frames/s, $cores threads"

if [ -x "$bench/bench_track" ]; then
    cap=$work/studio4-30
    if [ ! -f "$cap/truth_corners.csv" ]; then
        "$poise" synth "$(dirname "$0")/../data-synthetic/scenes/studio4.json" -o "$cap" --frames 30 \
            --no-calibration --threads "$cores" > "$work/synth-input.log" 2>&1
    fi
    run bench_track "$cap" "$cores"; s=$?
else
    s=2
fi
tl=$work/bench_track.log
row "track, full frame" "$(fig $s "$(grep -m1 -i '^full' "$tl" 2>/dev/null | sed -n 's/^[^ ]* *\([0-9.]*\) camera-frames.*/\1/p')")" "camera-frames/s"
row "track, ROI" "$(fig $s "$(grep -m1 -i '^roi' "$tl" 2>/dev/null | sed -n 's/^[^ ]* *\([0-9.]*\) camera-frames.*/\1/p')")" "camera-frames/s"

run bench_render 40 "$cores"; s=$?
row "render, 1280x720 2x supersampling" "$(fig $s "$(sed -n 's/.*: \([0-9.]*\) camera-frames\/s wall.*/\1/p' "$work/bench_render.log" 2>/dev/null)")" "camera-frames/s"

run bench_synth "$(dirname "$0")/../data-synthetic/scenes/studio4.json" 30 "$work/synth-out"; s=$?
row "synth, studio4 (render + encode)" "$(fig $s "$(sed -n 's/.*: \([0-9.]*\) camera-frames\/s.*/\1/p' "$work/bench_synth.log" 2>/dev/null)")" "camera-frames/s"

# fit --tracks on the whole studio4 capture at 10 frames/s (236 frames; the
# capture is made once into $work and kept).
if "$(dirname "$0")/fit_tracks_studio4.sh" "$poise" "$work/fit-tracks" 1 > "$work/fit_tracks.log" 2>&1; then
    ft=$(grep -m1 'frames:' "$work/fit_tracks.log")
    row "fit, tracks studio4 (whole fit)" "$(echo "$ft" | sed -n 's/.*; \([0-9.]*\) frames\/s whole fit.*/\1/p')" "frames/s, 1 thread"
    row "fit, tracks studio4 (tracking pass)" "$(echo "$ft" | sed -n 's/.*, \([0-9.]*\) frames\/s tracking pass.*/\1/p')" "frames/s, 1 thread"
else
    row "fit, tracks studio4" "failed" "frames/s"
fi

echo "poise benchmarks: $cores cores (nproc), load average at start $load"
printf '| %-34s | %12s | %-22s |\n' "benchmark" "figure" "unit"
printf '|%s|%s|%s|\n' "------------------------------------" "--------------" "------------------------"
printf '%s' "$rows"
echo "load average at end $(cut -d' ' -f1-3 /proc/loadavg); logs in $work"
