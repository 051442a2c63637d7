#!/bin/bash
# Benchmark of `poise fit --tracks` on studio4 (4 cameras 1280x720, 26 tags):
# the whole scene at FPS frames/s (default 10: 236 frames; 30, the scene's own
# rate: 706 frames; neutral stance, range of motion, idle, reach, crouch, step,
# turn), synthesised and tracked once into WORK_DIR (kept for re-runs; the
# default directory is per rate), then fitted RUNS times, the first 0.1 s as
# the static trial (--neutral). Prints per run: frames, wall and
# CPU seconds, the calibration's share (two passes of tracking + subject
# calibration), the final tracking pass, and frames/s for the whole fit and for
# the final pass alone; then MPJPE against the truth as a sanity check. Then
# the same tracks fitted with --subject (the subject the first run saved with
# --save-subject): tracking without calibration, as for a later take of the
# same performer.
# Usage: bench/fit_tracks_studio4.sh [POISE_BIN] [WORK_DIR] [RUNS] [FPS]
set -u
fps=${4:-10}
case $fps in '' | *[!0-9]*) echo "FPS must be a whole number of frames/s, got '$fps'" >&2; exit 2 ;; esac
work=${TMPDIR:-/tmp}/poise-bench-fit-tracks
[ "$fps" = 10 ] || work=$work-${fps}fps
source "$(dirname "$0")/lib.bash" "$work" "$@"
runs=${3:-1}
neutral=0:$((fps / 10))
bench_scene studio4 "$fps" --decimate 1
echo "fit --tracks studio4 ($fps frames/s, 4 cameras), load $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$runs"); do
    t=$(bench_time "$W/fit.err" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" \
        --layout "$S/layout.json" --neutral "$neutral" -o "$W/fit.bvh" --report "$W/fit.json" \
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
