#!/bin/bash
# poise synth from the command line: help, argument errors, a bad scene file
# (error names file:line:col), and a short mono run writing every output.
set -u
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; else echo "ok: $1"; fi; }
P="$POISE_BIN"
T="$POISE_TMP/cli_synth"
rm -rf "$T" && mkdir -p "$T"

"$P" synth --help >"$T/help.txt"; rc=$?
check "help exits 0" "[ $rc -eq 0 ]"
check "help names the outputs" "grep -q truth_corners.csv '$T/help.txt'"

"$P" synth 2>"$T/e1.txt"; rc=$?
check "no scene -> non-zero" "[ $rc -ne 0 ]"
check "one error line" "[ \$(wc -l <'$T/e1.txt') -eq 1 ] && grep -q '^poise: error: ' '$T/e1.txt'"

printf '{"motion": [{"type": "idle"}],\n "cameras": [{"width": 640, "height": 480, "fx": 500,\n   "position": [0, 1.4, 3], "zoom": 2}]}\n' >"$T/bad.json"
"$P" synth "$T/bad.json" -o "$T/out_bad" 2>"$T/e2.txt"; rc=$?
cat "$T/e2.txt"
check "bad scene -> non-zero" "[ $rc -ne 0 ]"
check "bad scene error names file:line:col" "grep -q 'bad.json:3:29: unknown key .zoom.' '$T/e2.txt'"
check "no output directory for a bad scene" "[ ! -e '$T/out_bad' ]"

"$P" synth "$POISE_SOURCE_DIR/data-synthetic/scenes/mono.json" -o "$T/mono" --frames 3 --seed 5 --no-calibration >"$T/out.txt" 2>"$T/err.txt"; rc=$?
cat "$T/out.txt" "$T/err.txt"
check "mono run exits 0" "[ $rc -eq 0 ]"
for f in front.avi rig.json layout.json placements_true.json truth.bvh truth_corners.csv; do
  check "writes $f" "[ -s '$T/mono/$f' ]"
done
check "no temporary files left" "[ -z \"\$(ls '$T/mono' | grep -i tmp)\" ]"
check "no progress on a non-terminal stderr" "[ ! -s '$T/err.txt' ]"
rows=$(grep -cv '^#' "$T/mono/truth_corners.csv")
check "truth rows = 1 header + 3 frames x 24 tags (mono: the front suit) ($rows)" "[ $rows -eq 73 ]"
check "header states the pixel convention" "grep -q 'OpenCV pixel-centre' '$T/mono/truth_corners.csv'"
exit $fail
