#!/bin/bash
# poise calibrate from the command line: a synthetic camera (mono scene: 150-view
# board sweep + floor still, rendered and detected through MJPG) recovered against
# its true rig (issue 5: focal 0.3 %, principal point 2 px, the true model within
# 0.2 px over the image, centre 2 mm, rotation 0.1 deg); OpenCV's real chessboard
# photos; the report; and bad inputs (no board, floor stills != cameras,
# unreadable image, bad board file, no detections, an unwritable --report) with
# one clear error line and
# an existing rig file left untouched.
set -u
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; else echo "ok: $1"; fi; }
P="$POISE_BIN"
T="$POISE_TMP/cli_calibrate"
PY=/usr/bin/python3
rm -rf "$T" && mkdir -p "$T"

"$P" calibrate --help >"$T/help.txt"; rc=$?
check "help exits 0" "[ $rc -eq 0 ] && grep -q -- '--floor' '$T/help.txt'"

"$P" synth "$POISE_SOURCE_DIR/data-synthetic/scenes/mono.json" -o "$T/mono" --frames 2 >/dev/null 2>&1
C="$T/mono/calib"
check "synth mono with calibration" "[ -s '$C/board.json' ]"
cams=$($PY -c "import json; print(' '.join(c['name'] for c in json.load(open('$T/mono/rig.json'))['cameras']))")
vids=""; floors=""
for c in $cams; do vids="$vids $C/$c.avi"; floors="$floors $C/floor_$c.png"; done
"$P" calibrate --board "$C/board.json" $vids --floor $floors --floor-board "$C/floor_board.json" \
  --floor-height 0.005 --names "$(echo $cams | tr ' ' ,)" -o "$T/rig.json" --report "$T/report.json" --truth "$T/mono/rig.json" >"$T/out.txt" 2>"$T/err.txt"; rc=$?
cat "$T/out.txt" "$T/err.txt"
check "calibrate exits 0" "[ $rc -eq 0 ]"
check "prints rms_px per camera" "grep -q 'rms_px' '$T/out.txt'"
check "prints the comparison with --truth" "grep -q 'vs truth: fx' '$T/out.txt'"
$PY - "$T/rig.json" "$T/mono/rig.json" "$T/report.json" >"$T/cmp.txt" <<'PYEOF'
import json, sys, math
est = json.load(open(sys.argv[1]))['cameras']; tru = json.load(open(sys.argv[2]))['cameras']
rep = json.load(open(sys.argv[3]))
ok = len(est) == len(tru)
for e, t, r in zip(est, tru, rep['cameras']):
    Re = [e['R'][i*3:i*3+3] for i in range(3)]; Rt = [t['R'][i*3:i*3+3] for i in range(3)]
    ce = [-sum(Re[k][i] * e['t'][k] for k in range(3)) for i in range(3)]
    ct = [-sum(Rt[k][i] * t['t'][k] for k in range(3)) for i in range(3)]
    tr = sum(Re[i][j] * Rt[i][j] for i in range(3) for j in range(3))
    ang = math.degrees(math.acos(max(-1, min(1, (tr - 1) / 2))))
    dc = 1e3 * math.dist(ce, ct); dfx = 100 * (e['fx'] / t['fx'] - 1)
    dpp = math.hypot(e['cx'] - t['cx'], e['cy'] - t['cy'])
    tm = r['truth']['model_worst_px']
    print("%s: fx %+.3f%%, principal point %.2f px, true model over the image %.3f px, centre %.2f mm, "
          "rotation %.3f deg, rms_px %.3f" % (e['name'], dfx, dpp, tm, dc, ang, r['rms_px']))
    # issue 5: focal 0.3 %, principal point 2 px, true model 0.2 px, extrinsics 2 mm and 0.1 deg
    # (measured, 150-view sweep, refine-edges 1: -0.004 %, 0.06 px, 0.087 px, 0.7 mm, 0.009 deg)
    ok &= abs(dfx) < 0.3 and dpp < 2 and tm < 0.2 and dc < 2 and ang < 0.1 and r['rms_px'] < 0.5
    # the report's comparison (poise_calib_compare) agrees with the one computed here
    tr = r['truth']
    agree = (abs(100 * tr['fx_rel'] - dfx) < 1e-6 and abs(tr['principal_px'] - dpp) < 1e-6 and
             abs(1e3 * tr['centre_m'] - dc) < 1e-3 and abs(tr['rotation_deg'] - ang) < 1e-3)
    if not agree: print("report's truth comparison disagrees:", tr)
    ok &= agree
sys.exit(0 if ok else 1)
PYEOF
rc=$?; cat "$T/cmp.txt"
check "synthetic camera recovered (focal 0.3%, pp 2 px, model 0.2 px, 2 mm, 0.1 deg)" "[ $rc -eq 0 ]"

# OpenCV's real chessboard photos: converges, RMS reported
"$P" calibrate --chessboard 9x6 --square 0.025 --images "$POISE_DATA"/opencv-chessboard/data/left0*.jpg \
  --fix-k3 -o "$T/chess.json" --report "$T/chess_report.json" >"$T/chess.txt" 2>&1; rc=$?
cat "$T/chess.txt"
check "chessboard photos calibrate" "[ $rc -eq 0 ] && [ -s '$T/chess.json' ]"
check "chessboard RMS below 0.5 px" "$PY -c \"import json,sys; sys.exit(0 if json.load(open('$T/chess_report.json'))['cameras'][0]['rms_px'] < 0.5 else 1)\""

cp "$T/rig.json" "$T/keep.json"
expect_fail() { # name, expected message, command...
  local name="$1" want="$2"; shift 2
  "$@" 2>"$T/e.txt" >/dev/null; local rc=$?
  check "$name -> non-zero with '$want'" "[ $rc -ne 0 ] && grep -q -- '$want' '$T/e.txt' && [ \$(grep -c '^poise: error' '$T/e.txt') -eq 1 ]"
  cmp -s "$T/keep.json" "$T/rig.json" || { echo "FAIL: $name touched the rig"; fail=1; }
}
expect_fail "no board" "give the board" "$P" calibrate $vids -o "$T/rig.json"
expect_fail "unwritable report" "no-such-dir/r.json" "$P" calibrate --board "$C/board.json" $vids -o "$T/rig.json" --report "$T/no-such-dir/r.json"
expect_fail "floor stills != cameras" "--floor stills for" "$P" calibrate --board "$C/board.json" $vids --floor $floors $floors -o "$T/rig.json"
echo "junk" >"$T/bad.png"
expect_fail "unreadable image" "bad.png" "$P" calibrate --board "$C/board.json" --images "$T/bad.png" -o "$T/rig.json"
printf '{"type": "apriltag_grid",\n "rows": 4 "cols": 6}\n' >"$T/badboard.json"
expect_fail "bad board file" "badboard.json:2:" "$P" calibrate --board "$T/badboard.json" $vids -o "$T/rig.json"
"$P" board --chessboard 4x3 --square 0.02 --dpi 60 -o "$T/blank.png" >/dev/null
expect_fail "no detections" "usable views" "$P" calibrate --board "$C/board.json" --images "$T/blank.png" -o "$T/rig.json"
$PY -c "import json; r = json.load(open('$T/mono/rig.json')); r['cameras'] *= 2; r['cameras'][1] = dict(r['cameras'][1], name='back'); json.dump(r, open('$T/two.json', 'w'))"
expect_fail "--truth with another camera count" "--truth" "$P" calibrate --board "$C/board.json" $vids -o "$T/rig.json" --truth "$T/two.json"
exit $fail
