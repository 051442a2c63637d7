#!/bin/bash
# Issue 5's synthetic calibration check on the full studio4 scene (4 cameras
# 1280x720, 150-view board sweeps + one floor still each): poise synth renders the
# sequences, poise calibrate detects the tags through the MJPG videos and solves,
# --truth compares with the true rig. Checks per camera: focal within 0.3 %,
# principal point within 2 px, the true model within 0.2 px over the image, centre
# within 2 mm, rotation within 0.1 deg. ~1.5 min Release on 2 cores, so it is not
# a ctest test (cli.calibrate checks the same on the one-camera mono scene).
# Usage: bench/calib_studio4.sh [POISE_BIN] [WORK_DIR]; exits 1 when a check fails.
set -u
here=$(cd "$(dirname "$0")" && pwd)
P=${1:-${POISE_BIN:-$here/../build/tools/poise}}
W=${2:-$(mktemp -d)}
mkdir -p "$W"
S=$W/studio4
C=$S/calib
t0=$(date +%s.%N)
"$P" synth "$here/../data-synthetic/scenes/studio4.json" -o "$S" --frames 1 >"$W/synth.log" 2>&1 ||
    { cat "$W/synth.log"; echo "calib_studio4: synth failed"; exit 1; }
t1=$(date +%s.%N)
cams="cam0 cam1 cam2 cam3"
vids=""; floors=""
for c in $cams; do vids="$vids $C/$c.avi"; floors="$floors $C/floor_$c.png"; done
"$P" calibrate --board "$C/board.json" $vids --floor $floors --floor-board "$C/floor_board.json" \
    --floor-height 0.005 --names cam0,cam1,cam2,cam3 -o "$W/rig.json" --report "$W/report.json" \
    --truth "$S/rig.json" >"$W/calibrate.log" 2>&1 ||
    { cat "$W/calibrate.log"; echo "calib_studio4: calibrate failed"; exit 1; }
t2=$(date +%s.%N)
/usr/bin/python3 - "$W/report.json" "$t0" "$t1" "$t2" <<'PYEOF'
import json, sys
rep = json.load(open(sys.argv[1])); t0, t1, t2 = map(float, sys.argv[2:5])
ok = True
print("studio4 calibration (synth %.0f s, calibrate %.0f s):" % (t1 - t0, t2 - t1))
for c in rep['cameras']:
    k = c['truth']
    good = (abs(k['fx_rel']) < 0.003 and abs(k['fy_rel']) < 0.003 and k['principal_px'] < 2 and
            k['model_worst_px'] < 0.2 and k['centre_m'] < 0.002 and k['rotation_deg'] < 0.1)
    ok &= good
    print("  %s: fx %+.3f%% fy %+.3f%%, principal point %.2f px, true model %.3f px (rms %.3f), "
          "centre %.2f mm, rotation %.3f deg; rms_px %.3f, %d/%d views used, %d flagged%s"
          % (c['name'], 100 * k['fx_rel'], 100 * k['fy_rel'], k['principal_px'], k['model_worst_px'],
             k['model_rms_px'], 1e3 * k['centre_m'], k['rotation_deg'], c['rms_px'], c['views_used'],
             c['views'], c['views_bad'], "" if good else "  FAIL"))
print("issue 5 (focal 0.3 %%, principal point 2 px, true model 0.2 px, 2 mm, 0.1 deg): %s"
      % ("met" if ok else "NOT met"))
sys.exit(0 if ok else 1)
PYEOF
