#!/usr/bin/env bash
# Issue 6 on the hard scene (3 cameras, strong distortion, tags at 0.6 x size,
# noise sigma 4, 5-sub-frame motion blur, JPEG quality 75): the first 6 s at 10
# frames/s (the neutral stance and most of the range of motion, 60 frames)
#   poise synth -> poise track (default options, then the small-tag options:
#   --decimate 1 --upsample 2 --min-white-black-diff 15 --follow 8
#   --refine-corners 1) -> poise fit --tracks --neutral 0:1 -> poise eval.
# Checked against truth_corners.csv (tags >= 90 % visible): the small-tag options
# find at least twice the detections of the defaults (measured 0.49 against 0.20
# of the visible tags) with corner RMS <= 0.25 px on tags >= 20 px (0.14), no
# corner more than 3 px off (max 2.4) and no id where no tag is. The fit's MPJPE
# is printed and bounded at 80 mm (measured 64.5): the issue's 15 mm is NOT met
# here; the wrist tags are 6-8 px wide (under one pixel a code cell) and never
# decode, so the hands and wrists carry most of the error (docs/tracking.md).
# At the scene's own 30 frames/s the whole clip fits to 13.0 mm
# (bench/fit_tracks_hard.sh; its ~6 min render and tracking are too slow for the suite, so
# .ci/run holds that 15 mm target in a stage of its own).
# POISE_TEST_QUICK=1 (the sanitizer build): 12 frames, the pipeline and loose
# bounds only.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" fit_hard

quick=${POISE_TEST_QUICK:-0}
frames=60
[ "$quick" = 1 ] && frames=12
S="$T/hard"
small="--decimate 1 --upsample 2 --min-white-black-diff 15 --follow 8 --refine-corners 1"
synth_and_track hard "--fps 10 --frames $frames" "$small --report $S/track.json" cam0 cam1 cam2
# The same videos with the default options, for the recall comparison.
if ! "$POISE" track --rig "$S/rig.json" "$S"/cam0.avi "$S"/cam1.avi "$S"/cam2.avi \
    -o "$S/default.csv" >"$T/track0.out" 2>"$T/track0.err"; then
    fail "track with the default options: $(cat "$T/track0.err")"
    echo "fit_hard: $checks passed, $fails failed"
    exit 1
fi
cat "$T/track0.out"

$PY - "$S" "$quick" <<'EOF' && ok || fail "hard tracking against the truth"
import json, math, sys
d, quick = sys.argv[1], sys.argv[2] == "1"
def rows(path, truth):
    out = {}
    for line in open(path):
        if line[0] in "#f":
            continue
        w = line.split(",")
        out[(int(w[0]), int(w[1]), int(w[2]))] = ([float(v) for v in w[3:11]],
                                                  float(w[11]), float(w[12]) if truth else 1)
    return out
T = rows(d + "/truth_corners.csv", True)
want = [k for k, v in T.items() if v[2] >= 0.9]
def score(name):
    D = rows(d + "/" + name, False)
    got = [k for k in want if k in D]
    wrong = [k for k in D if not (k in T and T[k][2] > 0)]
    se, n, worst = 0.0, 0, 0.0
    for k in got:
        e = [math.dist(D[k][0][2 * i:2 * i + 2], T[k][0][2 * i:2 * i + 2]) for i in range(4)]
        worst = max(worst, max(e))
        if T[k][1] >= 20:
            se, n = se + sum(x * x for x in e), n + 4
    return len(got) / len(want), math.sqrt(se / n) if n else 0, worst, len(wrong)
r0, e0, w0, x0 = score("default.csv")
r1, e1, w1, x1 = score("tracks.csv")
followed = json.load(open(d + "/track.json"))["followed"]
print("hard, %d visible tags: default options recall %.3f, corner RMS %.3f px (>= 20 px), "
      "worst %.2f px; small-tag options recall %.3f, RMS %.3f px, worst %.2f px, %d followed; "
      "wrong ids %d / %d" % (len(want), r0, e0, w0, r1, e1, w1, followed, x0, x1))
assert x1 == 0, x1
if quick:
    assert r1 >= r0, (r1, r0)
    sys.exit(0)
assert r1 >= 2 * r0 and r1 >= 0.45, (r1, r0)
assert e1 <= 0.25 and w1 <= 3.0, (e1, w1)
assert followed > 0
EOF

if "$POISE" fit --tracks "$S/tracks.csv" --rig "$S/rig.json" --layout "$S/layout.json" \
    --neutral 0:1 -o "$S/fit.bvh" --report "$S/fit.json" 2>"$T/fit.err" &&
    "$POISE" eval "$S/truth.bvh" "$S/fit.bvh" --json >"$S/eval.json" 2>>"$T/fit.err"; then
    ok
    $PY - "$S" "$quick" <<'EOF' && ok || fail "hard fit accuracy"
import json, sys
d, quick = sys.argv[1], sys.argv[2] == "1"
e = json.load(open(d + "/eval.json"))
r = json.load(open(d + "/fit.json"))
worst = sorted(e["per_joint_mm"].items(), key=lambda kv: -kv[1])[:5]
unseen = sorted(int(t) for t, v in r["per_tag_rms_px"].items() if v is None)
print("hard fit (%d frames): MPJPE %.1f mm (max %.0f), joint-angle RMS %.2f deg, segment "
      "directions %.2f deg; worst %s; tags never seen %s"
      % (e["frames"], e["mpjpe_mm"], e["max_error_mm"], e["angle_rms_deg"],
         e["segment_dir_rms_deg"], ", ".join("%s %.0f mm" % kv for kv in worst), unseen))
assert e["mpjpe_mm"] <= (200 if quick else 80), e["mpjpe_mm"]
EOF
else
    fail "fit --tracks: $(cat "$T/fit.err")"
fi

echo "fit_hard: $checks passed, $fails failed"
[ "$fails" -eq 0 ]
