#!/usr/bin/env bash
# The main job, end to end, on synthetic data with exact ground truth:
#   set-up (packages + build) -> render the studio4 capture (4 cameras wearing
#   AprilTags) -> track the tags -> fit the canonical body with Ceres -> restyle
#   the fitted clip with two shape sets -> before/after contact sheets -> a short
#   summary (accuracy against the truth, time per stage).
# Everything lands in one folder (default out/demo/), named at the end.
#
#   scripts/demo.sh [OUT_DIR]
#
# The capture is studio4's whole 23.5 s (a 10 s range of motion, then idle,
# reach, crouch, step and turn) rendered at 10 frames/s: 236 frames. Its first
# frames are the neutral stance, which the fit is told (--neutral 0:1).
#
# Environment: POISE_DEMO_FPS (default 10), POISE_DEMO_FRAMES (default: the
# whole motion), POISE_BUILD_DIR (default build), POISE_SKIP_SETUP=1 to skip
# the set-up.
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${POISE_BUILD_DIR:-build}"
case "$build" in /*) ;; *) build="$src/$build" ;; esac
out="${1:-$src/out/demo}"
fps="${POISE_DEMO_FPS:-10}"
frames_opt=()
[ -n "${POISE_DEMO_FRAMES:-}" ] && frames_opt=(--frames "$POISE_DEMO_FRAMES")

[ "${POISE_SKIP_SETUP:-0}" = 1 ] || "$src/scripts/setup.sh"
poise="$build/tools/poise"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
: >"$out/times.txt"

# stage NAME CMD...: runs a poise command, echoes it, records its wall time.
stage() {
    local name="$1"
    shift
    printf '\n== %s\n$ poise %s\n' "$name" "$*"
    local t0=$EPOCHREALTIME
    "$poise" "$@"
    awk -v n="$name" -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%s %.2f\n", n, b - a }' \
        >>"$out/times.txt"
}

cap="$out/capture"
stage render synth "$src/data-synthetic/scenes/studio4.json" -o "$cap" --fps "$fps" \
    "${frames_opt[@]}" --no-calibration
stage track track --rig "$cap/rig.json" "$cap"/cam0.avi "$cap"/cam1.avi "$cap"/cam2.avi "$cap"/cam3.avi \
    --decimate 1 -o "$out/tracks.csv" --report "$out/track_report.json"
stage fit fit --tracks "$out/tracks.csv" --rig "$cap/rig.json" --layout "$cap/layout.json" \
    --neutral 0:1 -o "$out/fitted.bvh" --report "$out/fit_report.json"
stage eval eval "$cap/truth.bvh" "$out/fitted.bvh" --json >"$out/eval.json"
stage restyle-tired restyle "$out/fitted.bvh" --set posture --intensity -0.8 \
    -o "$out/tired.bvh" --report "$out/tired_report.json"
stage restyle-recoil restyle "$out/fitted.bvh" --set recoil --intensity 1.0 --object 0.6,1.3,0.9 \
    -o "$out/recoil.bvh" --report "$out/recoil_report.json"
stage sheets render "$out/fitted.bvh" --compare "$out/tired.bvh" --sheet 4 -o "$out/before_after_tired.png"
"$poise" render "$out/fitted.bvh" --compare "$out/recoil.bvh" --sheet 4 -o "$out/before_after_recoil.png"

# Summary: accuracy against the synthetic truth and time per stage.
# json FILE KEY FORMAT: the first number under KEY in a report, printf-formatted.
json() {
    local v
    v=$(sed -n "s/.*\"$2\": *\([-0-9.eE+]*\).*/\1/p" "$1" | head -n 1)
    awk -v v="${v:-nan}" -v f="$3" 'BEGIN { printf f, v }'
}
{
    echo "poise demo: studio4 synthetic capture, $(json "$out/fit_report.json" frames %d) frames at $fps frames/s, 4 cameras"
    echo
    echo "accuracy against the synthetic truth (poise eval):"
    printf '  MPJPE                %s mm\n' "$(json "$out/eval.json" mpjpe_mm %.1f)"
    printf '  joint-angle RMS      %s deg\n' "$(json "$out/eval.json" angle_rms_deg %.2f)"
    printf '  segment directions   %s deg RMS\n' "$(json "$out/eval.json" segment_dir_rms_deg %.2f)"
    printf '  reprojection RMS     %s px\n' "$(json "$out/fit_report.json" reprojection_rms_px %.2f)"
    echo "restyles (poise restyle reports):"
    for s in tired recoil; do
        printf '  %-7s foot slide %s mm, COM error %s m, pops %s\n' "$s" \
            "$(json "$out/${s}_report.json" foot_slide_max_mm %.2f)" \
            "$(json "$out/${s}_report.json" com_error_max_m %.1e)" \
            "$(json "$out/${s}_report.json" pops %d)"
    done
    echo "time per stage (s):"
    awk '{ printf "  %-15s %6.2f\n", $1, $2; total += $2 } END { printf "  %-15s %6.2f\n", "total", total }' \
        "$out/times.txt"
    echo
    echo "before/after contact sheets: $out/before_after_tired.png, $out/before_after_recoil.png"
    echo "everything is in $out"
} | tee "$out/summary.txt"
