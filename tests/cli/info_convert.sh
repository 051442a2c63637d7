#!/usr/bin/env bash
# CLI behaviour of `poise info` and `poise convert`:
# - info maps every BVH under $POISE_DATA with the right preset and a height in
#   1.2..2.1 m, and its --json carries the documented keys;
# - --help teaches (usage, options, example) and exits 0;
# - every failure prints exactly one line "poise: error: ..." on stderr and exits
#   non-zero (unknown option, missing file, malformed BVH, bad unit, bad range,
#   bad map file);
# - a failing convert never touches an existing OUT; a good one replaces it whole.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" info_convert

expected_preset() {
    case "$1" in
    */bandai-namco-motiondataset/*) echo bandai ;;
    */cmu-bvh11/*) echo cmu-3dsmax ;;
    */assimp-testmodels/*) echo cmu-motionbuilder ;;
    */bvh-python/*) echo mixamo ;;
    */bvhio/*) echo biovision ;;
    *) echo unknown ;;
    esac
}

# 1. Every BVH in the data: right preset, plausible height, documented keys.
n=0
while IFS= read -r -d '' f; do
    n=$((n + 1))
    want=$(expected_preset "$f")
    if ! "$POISE" info "$f" --json >"$T/info.json" 2>"$T/info.err"; then
        fail "info $f: $(cat "$T/info.err")"
        continue
    fi
    line=$("$PY" - "$T/info.json" "$want" <<'EOF'
import json, sys
o = json.load(open(sys.argv[1]))
want = sys.argv[2]
need = ["joints", "frames", "fps", "unit", "unit_scale_m", "height_m", "preset", "unmapped",
        "channels", "duration_s", "frame_time", "warnings", "map"]
missing = [k for k in need if k not in o]
problems = []
if missing: problems.append("missing keys %s" % missing)
if o.get("preset") != want: problems.append("preset %r, want %r" % (o.get("preset"), want))
h = o.get("height_m")
if not isinstance(h, (int, float)) or not 1.2 <= h <= 2.1: problems.append("height %r" % h)
if not isinstance(o.get("joints"), int) or o["joints"] <= 0: problems.append("joints %r" % o.get("joints"))
if not isinstance(o.get("unmapped"), list): problems.append("unmapped not a list")
if abs(o["duration_s"] - o["frames"] * o["frame_time"]) > 1e-9: problems.append("duration")
if o["map"].get("pelvis") is None: problems.append("pelvis unmapped")
print(("BAD " + "; ".join(problems)) if problems else
      "ok %s %s %.3f m %s unmapped=%s" % (o["preset"], o["unit"], h, o["height_source"], o["unmapped"]))
EOF
)
    case "$line" in
    ok*) ok; echo "note: $(basename "$f"): ${line#ok }" ;;
    *) fail "info $f: $line" ;;
    esac
    # Text output names the same preset and height.
    "$POISE" info "$f" >"$T/info.txt" 2>/dev/null || fail "info text $f"
    grep -q "^rig map    preset $want" "$T/info.txt" && ok || fail "text preset for $f"
done < <(find "$DATA" -name '*.bvh' -print0 | sort -z)
[ "$n" -ge 22 ] && ok || fail "only $n BVH files found under $DATA"

CMU="$DATA/assimp-testmodels/test/models/BVH/01_01.bvh"
BANDAI="$DATA/bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh"

# --unit overrides detection and changes the scale and height consistently.
"$POISE" info "$CMU" --json --unit cm >"$T/cm.json" || fail "info --unit cm"
"$PY" - "$T/cm.json" <<'EOF' && ok || fail "info --unit cm: unit, scale or detected flag wrong"
import json, sys
o = json.load(open(sys.argv[1]))
sys.exit(0 if o["unit"] == "cm" and o["unit_scale_m"] == 0.01 and o["unit_detected"] is False else 1)
EOF

# --map applies a map file (the docs example) and reports it.
"$POISE" info "$CMU" --json --map "$POISE_SOURCE_DIR/docs/examples/rigmap-cmu-motionbuilder.json" >"$T/map.json" ||
    fail "info --map"
"$PY" - "$T/map.json" <<'EOF' && ok || fail "info --map: neck not overridden"
import json, sys
o = json.load(open(sys.argv[1]))
sys.exit(0 if o["map"]["neck"] == "Neck1" and o["preset"] == "cmu-motionbuilder" and o["map_file"] else 1)
EOF

# A renamed rig (no preset matches) is mapped by the heuristic and says so.
sed -e 's/\bHips\b/pelvis/; s/UpperLeg_\([LR]\)/thigh_\1/; s/LowerLeg_\([LR]\)/calf_\1/' \
    -e 's/UpperArm_\([LR]\)/upperarm_\1/; s/LowerArm_\([LR]\)/lowerarm_\1/; s/Shoulder_\([LR]\)/clavicle_\1/' \
    "$BANDAI" >"$T/renamed.bvh"
"$POISE" info "$T/renamed.bvh" --json >"$T/renamed.json" || fail "info renamed"
"$PY" - "$T/renamed.json" <<'EOF' && ok || fail "renamed rig: not mapped by the heuristic"
import json, sys
o = json.load(open(sys.argv[1]))
m = o["map"]
good = (o["preset"] is None and o["map_method"] == "heuristic" and o["unmapped"] == []
        and m["collar_l"] == "clavicle_L" and m["shoulder_l"] == "upperarm_L" and m["knee_r"] == "calf_R")
sys.exit(0 if good else 1)
EOF
"$POISE" info "$T/renamed.bvh" | grep -q "^rig map    heuristic (no preset matched)" && ok ||
    fail "text output does not say heuristic"

# 2. --help teaches and exits 0.
for c in info convert; do
    if "$POISE" "$c" --help >"$T/help.txt" 2>"$T/help.err"; then
        for w in usage: options: example: --help; do
            grep -q -- "$w" "$T/help.txt" && ok || fail "$c --help lacks '$w'"
        done
        [ ! -s "$T/help.err" ] && ok || fail "$c --help wrote to stderr"
    else
        fail "$c --help exit status"
    fi
done
for o in --json --unit --map; do grep -q -- "$o" <("$POISE" info --help) && ok || fail "info --help lacks $o"; done
for o in -o --unit --out-unit --frames; do
    grep -q -- "$o" <("$POISE" convert --help) && ok || fail "convert --help lacks $o"
done

# 3. Failures: exactly one line "poise: error: ..." on stderr, non-zero exit.
printf 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n' >"$T/malformed.bvh"
expect_error() { # expect_error WANT_SUBSTRING ARGS...
    local want=$1
    shift
    "$POISE" "$@" >"$T/out.txt" 2>"$T/err.txt"
    local rc=$?
    local lines
    lines=$(wc -l <"$T/err.txt")
    if [ $rc -eq 0 ]; then
        fail "poise $* exited 0"
    elif [ "$lines" -ne 1 ] || ! grep -q '^poise: error: ' "$T/err.txt"; then
        fail "poise $*: stderr is not one 'poise: error:' line: $(cat "$T/err.txt")"
    elif ! grep -qF -- "$want" "$T/err.txt"; then
        fail "poise $*: message lacks '$want': $(cat "$T/err.txt")"
    else
        ok
        echo "note: poise $* -> $(cat "$T/err.txt")"
    fi
}
expect_error "unknown option '--bogus'" info "$CMU" --bogus
expect_error "missing CLIP.bvh" info
expect_error "/no/such.bvh" info /no/such.bvh
expect_error "malformed.bvh:4" info "$T/malformed.bvh"
expect_error "unknown unit 'furlong'" info "$CMU" --unit furlong
expect_error "--unit needs a value" info "$CMU" --unit
expect_error "/no/map.json" info "$CMU" --map /no/map.json
printf '{"map": {"elbow_x": "LeftArm"}}\n' >"$T/badname.json"
expect_error "'elbow_x' is not a canonical joint" info "$CMU" --map "$T/badname.json"
printf '{"map": {"neck": "Nope"}}\n' >"$T/badsrc.json"
expect_error "'Nope': the clip has no joint" info "$CMU" --map "$T/badsrc.json"
printf '{"map": {\n "neck": "Neck1",,\n}}\n' >"$T/syntax.json"
expect_error "syntax.json:2:" info "$CMU" --map "$T/syntax.json"
expect_error "unknown option '--bogus'" convert "$CMU" -o "$T/x.bvh" --bogus
expect_error "missing IN.bvh" convert -o "$T/x.bvh"
expect_error "missing -o OUT.bvh" convert "$CMU"
expect_error "/no/such.bvh" convert /no/such.bvh -o "$T/x.bvh"
expect_error "malformed.bvh:4" convert "$T/malformed.bvh" -o "$T/x.bvh"
expect_error "unknown unit 'parsec'" convert "$CMU" -o "$T/x.bvh" --out-unit parsec
expect_error "first frame 9 is after last frame 3" convert "$CMU" -o "$T/x.bvh" --frames 9:3
expect_error "has frames 0..2751" convert "$CMU" -o "$T/x.bvh" --frames 10:5000
expect_error "has frames 0..2751" convert "$CMU" -o "$T/x.bvh" --frames 2752:
expect_error "expected A:B" convert "$CMU" -o "$T/x.bvh" --frames 12
expect_error "non-negative integers" convert "$CMU" -o "$T/x.bvh" --frames -3:5
expect_error "non-negative integers" convert "$CMU" -o "$T/x.bvh" --frames a:b
expect_error "/no/dir/out.bvh" convert "$CMU" -o /no/dir/out.bvh
[ ! -e "$T/x.bvh" ] && ok || fail "a failed convert created its output"

# 4. Atomic output: a failing convert over an existing OUT leaves it byte-identical;
#    a good one replaces it and leaves no temporary files behind.
printf 'precious\n' >"$T/keep.bvh"
cp "$T/keep.bvh" "$T/keep.orig"
"$POISE" convert "$CMU" -o "$T/keep.bvh" --frames 5:1 2>/dev/null && fail "bad range succeeded"
"$POISE" convert "$T/malformed.bvh" -o "$T/keep.bvh" 2>/dev/null && fail "malformed succeeded"
"$POISE" convert "$CMU" -o "$T/keep.bvh" --out-unit nope 2>/dev/null && fail "bad unit succeeded"
cmp -s "$T/keep.bvh" "$T/keep.orig" && ok || fail "failing convert changed an existing OUT"
"$POISE" convert "$CMU" -o "$T/keep.bvh" --frames 0:9 >"$T/summary.txt" || fail "good convert"
[ "$(wc -l <"$T/summary.txt")" -eq 1 ] && ok || fail "summary is not one line"
grep -q "frames 0..9 (10 of 2752)" "$T/summary.txt" && ok || fail "summary: $(cat "$T/summary.txt")"
echo "note: $(cat "$T/summary.txt")"
"$POISE" info "$T/keep.bvh" --json | "$PY" -c 'import json,sys; o=json.load(sys.stdin); sys.exit(0 if o["frames"]==10 and o["preset"]=="cmu-motionbuilder" else 1)' &&
    ok || fail "converted clip: wrong frames or rig"
ls "$T" | grep -q '\.tmp\.' && fail "temporary files left: $(ls "$T")" || ok

# Names and hierarchy kept: the joint lines of input and output agree.
"$POISE" convert "$DATA/bvh-python/tests/test_freebvh.bvh" -o "$T/mixamo.bvh" --out-unit m >/dev/null || fail "mixamo convert"
diff <(tr -d '\r' <"$DATA/bvh-python/tests/test_freebvh.bvh" | grep -oE '(ROOT|JOINT) .*' | sed 's/[[:space:]]*$//') \
    <(grep -oE '(ROOT|JOINT) .*' "$T/mixamo.bvh" | sed 's/[[:space:]]*$//') >/dev/null && ok ||
    fail "convert changed joint names or order"

echo "$checks checks passed, $fails failed"
[ "$fails" -eq 0 ]
