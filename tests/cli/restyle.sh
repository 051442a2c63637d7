#!/usr/bin/env bash
# CLI behaviour of `poise restyle` on a real Bandai clip (guide_normal, fitted in
# the command):
# - --help exits 0; the report carries the documented keys;
# - intensity 0 reproduces the input: on the source rig byte for byte what
#   `poise convert` writes of it (every channel exact); on the canonical rig a
#   canonical clip restyled at 0 is identical; --exaggerate 1 likewise;
# - an edit file naming a source joint (Hand_R) as gaze target works;
# - the example docs/examples/edits/reach-and-look.json meets its reach target
#   (beyond the arm: the torso bends) within 1 mm, without pops;
# - bad input (unknown set, malformed edit file with line:column, keys out of
#   order, unknown target joint, bad flags) -> one line "poise: error: ..." and a
#   non-zero exit, and an existing OUT is left untouched;
# - --batch: one bad clip is reported, the others are written, summary report.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" restyle
IN="$DATA/bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_guide_normal_001.bvh"

# One-line error, non-zero exit, OUT untouched.
expect_fail() {
    local want="$1"
    shift
    echo keep >"$T/out.bvh"
    "$POISE" restyle "$@" >"$T/stdout" 2>"$T/stderr"
    local rc=$?
    ok
    [ $rc -ne 0 ] || fail "accepted: $*"
    [ "$(wc -l <"$T/stderr")" -eq 1 ] || fail "not one line on stderr: $* -> $(cat "$T/stderr")"
    grep -q "^poise: error: .*$want" "$T/stderr" || fail "message for '$*' lacks '$want': $(cat "$T/stderr")"
    [ "$(cat "$T/out.bvh")" = keep ] || fail "OUT touched by failing: $*"
    echo "  error ok: $(cat "$T/stderr")"
}

"$POISE" restyle --help | grep -q "usage: poise restyle" && ok || fail "--help"

# Identity on the source rig, with a report.
"$POISE" convert "$IN" -o "$T/convert.bvh" >/dev/null || fail "convert"
"$POISE" restyle "$IN" --set posture --intensity 0 -o "$T/zero.bvh" --report "$T/zero.json" || fail "intensity 0"
cmp -s "$T/convert.bvh" "$T/zero.bvh" && ok || fail "intensity 0 on the source rig differs from the input"
"$POISE" restyle "$IN" --set posture --intensity 0 --solve-all -o "$T/zero-solved.bvh" >/dev/null || fail "solve-all"
$PY - "$T/convert.bvh" "$T/zero-solved.bvh" <<'PYEOF' && ok || fail "solved identity beyond 1e-4"
import sys
def rows(p):
    t = open(p).read().split("MOTION")[1].split("\n")[3:]
    return [[float(x) for x in l.split()] for l in t if l.strip()]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
assert len(a) == len(b)
d = max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
print("  intensity 0, every frame solved: largest channel change %.2e" % d)
sys.exit(0 if d <= 1e-4 else 1)
PYEOF
$PY - "$T/zero.json" <<'PYEOF' && ok || fail "report keys"
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("frames", "fps", "foot_slide_max_mm", "com_error_max_m", "reach_error_max_m", "pops", "time_s"):
    assert k in r, k
assert r["frames"] == 86 and abs(r["fps"] - 30) < 0.01, r
PYEOF
"$POISE" restyle "$IN" --exaggerate 1 -o "$T/x1.bvh" >/dev/null || fail "exaggerate 1"
cmp -s "$T/convert.bvh" "$T/x1.bvh" && ok || fail "--exaggerate 1 differs from the input"

# Canonical rig: a canonical clip restyled at intensity 0 is identical.
"$POISE" restyle "$IN" --set posture --intensity 0 --rig canonical -o "$T/can.bvh" >/dev/null || fail "canonical out"
"$POISE" restyle "$T/can.bvh" --set posture --intensity 0 -o "$T/can0.bvh" >/dev/null || fail "canonical in"
cmp -s "$T/can.bvh" "$T/can0.bvh" && ok || fail "canonical identity"
"$POISE" restyle "$T/can.bvh" --set posture --intensity -0.8 -o "$T/can-hunch.bvh" --report "$T/can.json" >/dev/null || fail "canonical posture"
$PY - "$T/can.json" <<'PYEOF' && ok || fail "canonical posture figures"
import json, sys
r = json.load(open(sys.argv[1]))
print("  canonical input, posture -0.8: slide %.4f mm, COM %.2e m, pops %d, %.0f frames/s (restyle alone)"
      % (r["foot_slide_max_mm"], r["com_error_max_m"], r["pops"], r["frames"] / r["restyle_time_s"]))
assert not r["fitted"] and r["foot_slide_max_mm"] <= 2 and r["com_error_max_m"] <= 0.01 and r["pops"] == 0
PYEOF

# An edit naming a source joint and a canonical one.
cat >"$T/gaze.json" <<'JEOF'
{"layers": [{"set": "posture", "intensity": [{"at": 0, "value": 0}, {"at": 20, "value": -0.5}]}],
 "gaze": [{"target": "Hand_R", "frames": [30, 60], "blend_in": 10, "blend_out": 10}]}
JEOF
"$POISE" restyle "$IN" --edit "$T/gaze.json" -o "$T/gaze.bvh" --report "$T/gaze.json.out" >/dev/null && ok || fail "gaze at a source joint"

# The documented example: a reach beyond the arm (the torso bends to help) with
# a gaze and a recoil, on the source rig; the target is met within 1 mm.
"$POISE" restyle "$IN" --edit "$POISE_SOURCE_DIR/docs/examples/edits/reach-and-look.json" \
    -o "$T/reach.bvh" --report "$T/reach.json" >/dev/null || fail "reach-and-look example"
$PY - "$T/reach.json" <<'PYEOF' && ok || fail "reach-and-look figures"
import json, sys
r = json.load(open(sys.argv[1]))
print("  reach-and-look.json: reach error %.2e m, pops %d, COM %.2e m, slide %.4f mm, %.0f torso-help "
      "evaluations per reach frame, %.0f frames/s (restyle alone)"
      % (r["reach_error_max_m"], r["pops"], r["com_error_max_m"], r["foot_slide_max_mm"],
         r["reach_evals_mean"], r["frames"] / r["restyle_time_s"]))
assert r["reach_error_max_m"] <= 1e-3 and r["pops"] == 0, r
assert r["com_error_max_m"] <= 0.01 and r["foot_slide_max_mm"] <= 2, r
PYEOF

# Bad input.
expect_fail "unknown shape set 'slouch'" "$IN" --set slouch --intensity 1 -o "$T/out.bvh"
printf '{\n  "layers": [\n    {"set": "posture",, "intensity": 1}\n  ]\n}\n' >"$T/bad.json"
expect_fail "bad.json:3:" "$IN" --edit "$T/bad.json" -o "$T/out.bvh"
printf '{"layers": [{"set": "posture", "intensity": [{"at": 9, "value": 0}, {"at": 3, "value": 1}]}]}\n' >"$T/order.json"
expect_fail "out of order" "$IN" --edit "$T/order.json" -o "$T/out.bvh"
printf '{"reach": [{"hand": "left", "target": "Tail", "frames": [1, 9]}]}\n' >"$T/joint.json"
expect_fail "unknown joint 'Tail'" "$IN" --edit "$T/joint.json" -o "$T/out.bvh"
expect_fail "outside the range" "$IN" --set posture --intensity 3 -o "$T/out.bvh"
expect_fail "needs --intensity" "$IN" --set posture -o "$T/out.bvh"
expect_fail "nothing to do" "$IN" -o "$T/out.bvh"
expect_fail "cannot" "$T/missing.bvh" --set posture --intensity 1 -o "$T/out.bvh"

# Batch with one bad clip.
mkdir -p "$T/lib" "$T/libout"
cp "$IN" "$T/lib/guide.bvh"
printf 'HIERARCHY\nROOT x\n{\n' >"$T/lib/broken.bvh"
"$POISE" restyle --batch "$T/lib" -o "$T/libout" --jobs 2 --set posture --intensity -0.5 --report "$T/batch.json" >"$T/batch.out" 2>"$T/batch.err"
rc=$?
ok
[ $rc -ne 0 ] || fail "batch with a bad clip exits 0"
[ -s "$T/libout/guide.bvh" ] || fail "good clip not written in batch"
[ ! -e "$T/libout/broken.bvh" ] || fail "bad clip written"
grep -q "broken.bvh" "$T/batch.err" || fail "bad clip not reported"
$PY - "$T/batch.json" <<'PYEOF' && ok || fail "batch summary"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["clips"] == 2 and r["restyled"] == 1 and r["failed"] == 1, r
PYEOF
cat "$T/batch.out"

echo "$checks checks, $fails failed"
[ $fails -eq 0 ]
