#!/bin/bash
# Benchmark of `poise fit --tracks` on studio4 (4 cameras 1280x720, 26 tags):
# the whole scene at 10 frames/s (236 frames: neutral stance, range of motion,
# idle, reach, crouch, step, turn), synthesised and tracked once into WORK_DIR
# (kept for re-runs), then fitted RUNS times. Prints per run: frames, wall and
# CPU seconds, the calibration's share (two passes of tracking + subject
# calibration), the final tracking pass, and frames/s for the whole fit and for
# the final pass alone; then MPJPE against the truth as a sanity check. Then
# the same tracks fitted with --subject (the subject the first run saved with
# --save-subject): tracking without calibration, as for a later take of the
# same performer.
# Usage: bench/fit_tracks_studio4.sh [POISE_BIN] [WORK_DIR] [RUNS]
set -u
source "$(dirname "$0")/lib.bash" "${TMPDIR:-/tmp}/poise-bench-fit-tracks" "$@"
runs=${3:-1}
bench_scene studio4 10 --decimate 1
echo "fit --tracks studio4 (10 frames/s, 4 cameras), load $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$runs"); do
    t=$(bench_time "$W/fit.err" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" \
        --layout "$S/layout.json" --neutral 0:1 -o "$W/fit.bvh" --report "$W/fit.json" \
        --save-subject "$W/subject.json") || exit 1
    "$P" eval "$S/truth.bvh" "$W/fit.bvh" --json >"$W/eval.json" || exit 1
    /usr/bin/python3 - "$W/fit.json" "$W/eval.json" $t <<'EOF'
import json, sys
r, e = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
wall, cpu = float(sys.argv[3]), float(sys.argv[4]) + float(sys.argv[5])
track = r["time_s"] - r["calibration_time_s"]
print("  %d frames: %.2f s wall, %.2f s CPU; calibration %.2f s, final tracking pass %.2f s; "
      "%.1f frames/s whole fit, %.0f frames/s tracking pass; MPJPE %.2f mm"
      % (r["frames"], wall, cpu, r["calibration_time_s"], track, r["frames"] / wall,
         r["frames"] / track, e["mpjpe_mm"]))
EOF
done
for r in $(seq 1 "$runs"); do
    t=$(bench_time "$W/fit.err" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" \
        --subject "$W/subject.json" -o "$W/fit_subject.bvh" --report "$W/fit_subject.json") ||
        exit 1
    "$P" eval "$S/truth.bvh" "$W/fit_subject.bvh" --json >"$W/eval_subject.json" || exit 1
    /usr/bin/python3 - "$W/fit_subject.json" "$W/eval_subject.json" $t <<'EOF'
import json, sys
r, e = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
wall, cpu = float(sys.argv[3]), float(sys.argv[4]) + float(sys.argv[5])
print("  --subject (no calibration): %d frames: %.2f s wall, %.2f s CPU; %.1f frames/s; "
      "MPJPE %.2f mm" % (r["frames"], wall, cpu, r["frames"] / wall, e["mpjpe_mm"]))
EOF
done
