#!/usr/bin/env bash
# CLI behaviour of `poise pose` and `poise sets`:
# - the neutral pose is balanced with the feet fixed and needs no optimisation;
# - shape sets switch their states (posture: Large C below 0, Small S above),
#   recoil moves the COM away from the object, reach targets are met or flagged;
# - the report carries the documented keys; its params round-trip through
#   --params to the same BVH; user shape sets and parameter files from
#   docs/examples/ work;
# - every failure prints one line "poise: error: ..." and exits non-zero without
#   writing (or touching) the output; --help teaches.
source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" pose

# json FILE EXPR: evaluates a Python expression over the parsed report `r`.
json() { "$PY" -c "import json,sys; r=json.load(open(sys.argv[1])); print($2)" "$1"; }
check() { # check DESCRIPTION FILE PYTHON-BOOL-EXPR
    local v
    v=$(json "$2" "$3" 2>&1)
    if [ "$v" = "True" ]; then ok; else fail "$1 ($3 -> $v)"; fi
}

# --- help ---
out=$("$POISE" pose --help) && [[ "$out" == *usage:* && "$out" == *--reach* && "$out" == *example* ]] && ok || fail "pose --help"
out=$("$POISE" sets --help) && [[ "$out" == *usage:* ]] && ok || fail "sets --help"

# --- neutral ---
if "$POISE" pose -o "$T/neutral.bvh" --report "$T/neutral.json" >"$T/out.txt" 2>"$T/err.txt"; then ok; else fail "neutral pose: $(cat "$T/err.txt")"; fi
grep -q '^HIERARCHY' "$T/neutral.bvh" && grep -q 'ROOT pelvis' "$T/neutral.bvh" && grep -q 'Frames: 1' "$T/neutral.bvh" && ok || fail "neutral BVH is a 1-frame canonical rig"
for j in abdomen chest neck head collar_l shoulder_l elbow_l wrist_l collar_r shoulder_r elbow_r wrist_r hip_l knee_l ankle_l hip_r knee_r ankle_r; do
    grep -q "JOINT $j\$" "$T/neutral.bvh" || fail "joint $j missing"
done
ok
for k in com_xz com_target_xz com_error_m inside_support feet_drift_m reach iterations objective solve_us params; do
    check "report key $k" "$T/neutral.json" "'$k' in r"
done
check "neutral COM on target" "$T/neutral.json" "r['com_error_m'] <= 1e-3 and r['inside_support']"
check "neutral feet fixed" "$T/neutral.json" "r['feet_drift_m'] <= 1e-6"
check "neutral needs no iterations" "$T/neutral.json" "r['iterations'] == 0"
check "reach keys" "$T/neutral.json" "all(k in r['reach'][s] for s in ('left','right') for k in ('target','error_m','reachable'))"
check "params carry states" "$T/neutral.json" "r['params']['sagittal_class'] == 'straight' and r['params']['collar_y_state'] in ('aligned','opposed')"

# --- posture switch ---
"$POISE" pose --set posture --intensity -1 -o "$T/hunch.bvh" --report "$T/hunch.json" >/dev/null 2>&1 || fail "posture -1"
"$POISE" pose --set posture --intensity 1 -o "$T/erect.bvh" --report "$T/erect.json" >/dev/null 2>&1 || fail "posture 1"
check "posture -1 is Large C" "$T/hunch.json" "r['params']['sagittal_class'] == 'large-c' and r['params']['knee_l'] > 0.2"
check "posture +1 is Small S, knees straight" "$T/erect.json" "r['params']['sagittal_class'] == 'small-s' and r['params']['knee_l'] == 0"
check "posture switch declared" "$T/erect.json" "r['set']['switches'] == [0.0]"

# --- recoil moves the COM away from the object ---
"$POISE" pose --set recoil --intensity 0 --object 0.6,1.3,0.8 -o "$T/r0.bvh" --report "$T/r0.json" >/dev/null 2>&1 || fail "recoil 0"
"$POISE" pose --set recoil --intensity 1.2 --object 0.6,1.3,0.8 -o "$T/r1.bvh" --report "$T/r1.json" >/dev/null 2>&1 || fail "recoil 1.2"
d0=$(json "$T/r0.json" "((r['com_xz'][0]-0.6)**2+(r['com_xz'][1]-0.8)**2)**0.5")
d1=$(json "$T/r1.json" "((r['com_xz'][0]-0.6)**2+(r['com_xz'][1]-0.8)**2)**0.5")
"$PY" -c "import sys; sys.exit(0 if $d1 > $d0 + 0.02 else 1)" && ok || fail "recoil COM away from object ($d0 -> $d1)"
check "recoil gazes at the object" "$T/r1.json" "r['gaze'] is not None and r['params']['gaze'] == [0.6, 1.3, 0.8]"

# --- reach: met, and flagged when out of reach ---
"$POISE" pose --set beauty-line --reach right=-0.3,1.15,0.55 -o "$T/reach.bvh" --report "$T/reach.json" >/dev/null 2>&1 || fail "reach"
check "reachable target met within 1 mm" "$T/reach.json" "r['reach']['right']['reachable'] and r['reach']['right']['error_m'] <= 1e-3 and r['com_error_m'] <= 1e-3"
"$POISE" pose --reach left=0.3,1.2,2.5 -o "$T/far.bvh" --report "$T/far.json" >/dev/null 2>&1 || fail "far reach solves"
check "unreachable target flagged with the closest distance" "$T/far.json" "not r['reach']['left']['reachable'] and abs(r['reach']['left']['error_m'] - (r['reach']['left']['shoulder_target_m'] - r['reach']['left']['max_reach_m'])) < 1e-6"

# --- params round trip ---
json "$T/reach.json" "json.dumps(r['params'])" >"$T/params.json"
"$POISE" pose --params "$T/params.json" -o "$T/reach2.bvh" >/dev/null 2>&1 || fail "params from a report"
cmp -s <(sed -n '/^MOTION/,$p' "$T/reach.bvh") <(sed -n '/^MOTION/,$p' "$T/reach2.bvh") && ok || fail "report params reproduce the pose"

# --- examples ---
for f in "$SRC"/docs/examples/shape-*.json; do
    "$POISE" pose --shape "$f" --intensity 1 --object 0.8,1.4,0.6 -o "$T/ex.bvh" >/dev/null 2>"$T/err.txt" && ok || fail "example $f: $(cat "$T/err.txt")"
done
"$POISE" pose --params "$SRC/docs/examples/params-reach.json" -o "$T/exp.bvh" --report "$T/exp.json" >/dev/null 2>"$T/err.txt" && ok || fail "params example: $(cat "$T/err.txt")"
check "params example applied" "$T/exp.json" "r['params']['dominant'] == 'left' and r['reach']['right']['reachable']"

# --- perturbation: reproducible per seed, different across seeds ---
motion() { sed -n '/^MOTION/,$p' "$1"; }
"$POISE" pose --set interest --object 0.5,1.3,0.7 -o "$T/i0.bvh" >/dev/null 2>&1 || fail "interest"
"$POISE" pose --set interest --object 0.5,1.3,0.7 --perturb 0.2 --seed 7 -o "$T/i7a.bvh" >/dev/null 2>&1 || fail "perturb"
"$POISE" pose --set interest --object 0.5,1.3,0.7 --perturb 0.2 --seed 7 -o "$T/i7b.bvh" >/dev/null 2>&1 || fail "perturb again"
"$POISE" pose --set interest --object 0.5,1.3,0.7 --perturb 0.2 --seed 8 -o "$T/i8.bvh" >/dev/null 2>&1 || fail "perturb seed 8"
cmp -s <(motion "$T/i7a.bvh") <(motion "$T/i7b.bvh") && ok || fail "same seed, same pose"
cmp -s <(motion "$T/i7a.bvh") <(motion "$T/i8.bvh") && fail "other seed, same pose" || ok
cmp -s <(motion "$T/i0.bvh") <(motion "$T/i7a.bvh") && fail "perturbation changed nothing" || ok

# --- sets ---
out=$("$POISE" sets) || fail "sets"
for s in posture beauty-line recoil strong-recoil interest interest-c; do [[ "$out" == *"$s  ["* ]] || fail "sets lists $s"; done
ok
"$POISE" sets --json >"$T/sets.json" || fail "sets --json"
check "sets --json" "$T/sets.json" "len(r) == 6 and all('intensity' in s and 'drives' in s and 'switches' in s for s in r)"
"$POISE" sets --show posture >"$T/posture.json" && "$POISE" pose --shape "$T/posture.json" --intensity -1 -o "$T/p2.bvh" >/dev/null 2>&1 && ok || fail "sets --show gives a usable set"
cmp -s <(sed -n '/^MOTION/,$p' "$T/hunch.bvh") <(sed -n '/^MOTION/,$p' "$T/p2.bvh") && ok || fail "built-in and its JSON give the same pose"

# --- errors: one line, non-zero, nothing written, existing output untouched ---
echo keep >"$T/keep.bvh"
printf '{\n  "name": "bad",\n  "intensity": [-1, 1],\n  "keys": [{"at": 1, "values": {"wobble": 1}}]\n}\n' >"$T/bad-param.json"
printf '{\n  "name": "bad",\n  "intensity": [-1, 1]\n  "keys": []\n}\n' >"$T/bad-syntax.json"
printf '{"sagittal_class": "wiggly"}\n' >"$T/bad-class.json"
expect_error() { # expect_error PATTERN ARGS...
    local pat=$1
    shift
    "$POISE" pose "$@" -o "$T/keep.bvh" >/dev/null 2>"$T/err.txt"
    local rc=$?
    local lines
    lines=$(wc -l <"$T/err.txt")
    if [ $rc -ne 0 ] && [ "$lines" -eq 1 ] && grep -q "^poise: error: .*$pat" "$T/err.txt" && [ "$(cat "$T/keep.bvh")" = keep ]; then
        ok
    else
        fail "error case '$*' (rc $rc, $lines lines): $(cat "$T/err.txt")"
    fi
}
expect_error "unknown shape set 'sulk'" --set sulk
expect_error "outside its range" --set posture --intensity 3
expect_error "expected a number" --set posture --intensity nan
expect_error "inside the body" --reach left=0,1.25,0
expect_error "bad-param.json:4:.*wobble" --shape "$T/bad-param.json"
expect_error "bad-syntax.json:4:" --shape "$T/bad-syntax.json"
expect_error "wiggly" --params "$T/bad-class.json"
expect_error "unknown option" --wobble
expect_error "expected left=x,y,z" --reach middle=1,1,1
expect_error "object" --set recoil --object 0,1.2,0
"$POISE" pose --set posture >/dev/null 2>"$T/err.txt"; [ $? -ne 0 ] && grep -q "^poise: error: .*-o POSE.bvh" "$T/err.txt" && ok || fail "missing -o"
ls "$T"/keep.bvh.tmp.* >/dev/null 2>&1 && fail "temporary file left behind" || ok

echo "pose.sh: $checks checks passed, $fails failed"
[ $fails -eq 0 ]
