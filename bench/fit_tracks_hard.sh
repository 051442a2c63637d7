#!/bin/bash
# Measurement of `poise fit --tracks` on the hard scene (3 cameras, strong
# distortion, tags at 0.6 x size, noise, motion blur, JPEG) at its own 30
# frames/s, the whole clip (604 frames): too slow for the test suite (the
# render and tracking take ~6 min on 2 cores; tests/cli/fit_hard.sh checks the first
# 6 s at 10 frames/s instead, where the 0.8 shutter blurs 3x more and the small
# limb tags decode half as often). Synthesised and tracked once into WORK_DIR
# (kept for re-runs) with the small-tag tracking options, then fitted with
# --neutral 0:1. Prints the fit's time, MPJPE, joint-angle RMS, the worst
# joints and frames, and issue 6's hard target (MPJPE <= 15 mm); exits 1 when
# the target is not met, so CI can hold it (.ci/run runs this script).
# Usage: bench/fit_tracks_hard.sh [POISE_BIN] [WORK_DIR]
set -u
source "$(dirname "$0")/lib.bash" "${TMPDIR:-/tmp}/poise-bench-fit-hard" "$@"
# the small-tag options (docs/tracking.md); the render and tracking take ~6 min
bench_scene hard 30 --decimate 1 --upsample 2 --min-white-black-diff 15 --follow 8 \
    --refine-corners 1
echo "fit --tracks hard (30 frames/s, 3 cameras), load $(cut -d' ' -f1-3 /proc/loadavg)"
t=$(bench_time "$W/fit.err" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" \
    --layout "$S/layout.json" --neutral 0:1 -o "$W/fit.bvh" --report "$W/fit.json") || exit 1
"$P" eval "$S/truth.bvh" "$W/fit.bvh" --json >"$W/eval.json" || exit 1
/usr/bin/python3 - "$W/fit.json" "$W/eval.json" $t <<'EOF'
import json, sys
r, e = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
wall, cpu = float(sys.argv[3]), float(sys.argv[4]) + float(sys.argv[5])
pj = e["per_joint_mm"]
pf = e["per_frame_mm"]
worst_j = sorted(pj, key=pj.get, reverse=True)[:5]
worst_f = sorted(range(len(pf)), key=pf.__getitem__, reverse=True)[:5]
print("  %d frames: %.1f s wall, %.1f s CPU (calibration %.1f s); reprojection %.3f px, "
      "%d flagged" % (r["frames"], wall, cpu, r["calibration_time_s"], r["reprojection_rms_px"],
                      len(r["flagged_frames"])))
print("  MPJPE %.2f mm (max %.0f), joint-angle RMS %.2f deg, segment directions %.2f deg"
      % (e["mpjpe_mm"], e["max_error_mm"], e["angle_rms_deg"], e["segment_dir_rms_deg"]))
print("  worst joints: " + ", ".join("%s %.0f mm" % (j, pj[j]) for j in worst_j))
print("  worst frames: " + ", ".join("%d (%.0f mm)" % (f, pf[f]) for f in worst_f))
met = e["mpjpe_mm"] <= 15
print("  issue 6 hard target, MPJPE <= 15 mm: %s" % ("met" if met else "NOT met"))
sys.exit(0 if met else 1)
EOF
