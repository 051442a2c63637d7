#!/usr/bin/env bash
# Issue 6's single-camera check on the mono scene, using only what a user has
# (the one video, the rig, the nominal layout):
#   poise synth mono --fps 10 (17 s: a 10 s range of motion, idle, reach left,
#   idle; 171 frames; one 1280x720 camera 2.6 m in front at 1.4 m, 0.3 m to the
#   performer's left; the front suit, data-synthetic/layouts/front_suit.json)
#   -> poise track --decimate 1 -> poise fit --tracks --neutral 0:1 -> poise eval.
# Checked against the synthetic truth:
#   - every segment the fit needs (pelvis, abdomen, chest, head, upper arms,
#     forearms, hands, thighs, shanks, feet) has a tag detected in >= 75 % of
#     the frames (measured: 80-100 %; the default suit's left upper arm,
#     forearms and hands are decoded in 0-15 %);
#   - MPJPE <= 25 mm: measured 5.99 mm since df477e9's fitter (9.3 mm before;
#     the default suit: 78 mm; seed 5, other true placements and noise: 17.6 mm
#     before). Joint-angle RMS printed and bounded at 12 deg (measured 4.65,
#     7.8 before; the default suit 31). Worst points: the hands
#     (hand_l 24 mm) and the right shoulder (17 mm). In the range
#     of motion's arm phase (0.4-2 s) the forearms point at the camera with the
#     hands up, every forearm tag is edge-on, the 12 px hand tags are not
#     decoded and the fit bridges the arms (max error 0.52 m there, printed).
# POISE_TEST_QUICK=1 (the sanitizer build in .ci/run) renders at 3 frames/s and
# checks the pipeline and a loose bound only: the accuracy is the Release run's.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" fit_mono

quick=${POISE_TEST_QUICK:-0}
fps=10 neutral=0:1 # the first 0.1 s are within 0.6 deg of the neutral stance
[ "$quick" = 1 ] && fps=3 neutral=0:0
S="$T/mono"
synth_and_track mono "--fps $fps" "--decimate 1" front

if "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" \
    --neutral $neutral -o "$S/fit.bvh" --report "$S/fit.json" 2>"$T/fit.err" &&
    "$POISE" eval "$S/truth.bvh" "$S/fit.bvh" --json >"$S/eval.json" 2>>"$T/fit.err"; then
    ok
    $PY - "$S" "$quick" <<'EOF' && ok || fail "mono accuracy"
import json, sys
d, quick = sys.argv[1], sys.argv[2] == "1"
r = json.load(open(d + "/fit.json"))
e = json.load(open(d + "/eval.json"))
segment = {str(t["id"]): t["segment"] for t in json.load(open(d + "/layout.json"))["tags"]}
frames, seen = set(), {}
for line in open(d + "/tracks.csv"):
    if line[0].isdigit():
        f, _, tag = line.split(",")[:3]
        seen.setdefault(segment[tag], set()).add(int(f))
nframes = r["frames"]
needed = ["pelvis", "abdomen", "chest", "head"] + [
    j + s for j in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle") for s in ("_l", "_r")]
share = {j: len(seen.get(j, ())) / nframes for j in needed}
pj = e["per_joint_mm"]
worst = sorted(pj, key=pj.get)[-3:]
print("mono (%d frames): MPJPE %.2f mm (max %.0f), joint-angle RMS %.2f deg, segment directions "
      "%.2f deg, reprojection %.3f px, %d joint-frames bridged; worst %s"
      % (nframes, e["mpjpe_mm"], e["max_error_mm"], e["angle_rms_deg"], e["segment_dir_rms_deg"],
         r["reprojection_rms_px"], r["bridged_joint_frames"],
         ", ".join("%s %.1f mm" % (j, pj[j]) for j in reversed(worst))))
print("frames with a detected tag: " + " ".join("%s %.0f%%" % (j, 100 * v) for j, v in share.items()))
if quick:
    assert e["mpjpe_mm"] <= 60, e["mpjpe_mm"]
    sys.exit(0)
low = {j: v for j, v in share.items() if v < 0.75}
assert not low, "segments seen in < 75 %% of the frames: %s" % low
assert e["mpjpe_mm"] <= 25.0, "MPJPE %.2f mm" % e["mpjpe_mm"]
assert e["angle_rms_deg"] <= 12.0, e["angle_rms_deg"]
EOF
else
    fail "fit --tracks: $(cat "$T/fit.err")"
fi

echo "fit_mono: $checks passed, $fails failed"
[ "$fails" -eq 0 ]
