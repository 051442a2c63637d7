#!/usr/bin/env bash
# Client test: Blender's own BVH importer (Debian `blender`, headless) reads the
# BVH files our writer produces from real clips, and the world positions of its
# pose bones (heads = joints, tails = End Sites, 6 frames per clip) agree with our
# FK within 0.1 mm after converting Blender's Z-up back to Y-up. Prints one JSON
# line per clip with the max difference. The importer's Python 3.11 'rU' bug is
# patched in blender_positions.py (see ../shared/DEPENDENCIES.md).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CLIENT_NAME=blender
. "$here/common.bash"

command -v blender >/dev/null 2>&1 || client_missing "Blender (blender)"
blender --version 2>/dev/null | head -1

client_prepare
# One Blender process for all clips (start-up is the slow part). Blender's own
# chatter goes to a log; our JSON lines are the lines starting with '{'.
log="$CLIENT_WORK/blender.log"
status=0
blender -b --factory-startup --python-exit-code 1 \
    --python "$here/blender_positions.py" -- "$CLIENT_TOL_MM" "${CLIENT_JSON[@]}" >"$log" 2>&1 ||
    status=1
grep -E '^\{|^blender:|Error|Traceback' "$log" || true
if [ $status -ne 0 ]; then
    echo "FAIL: Blender run failed; last lines of $log:" >&2
    tail -n 20 "$log" >&2
    exit 1
fi
n=$(grep -c '^{' "$log" || true)
if [ "$n" -ne ${#CLIENT_JSON[@]} ]; then
    echo "FAIL: Blender reported $n of ${#CLIENT_JSON[@]} clips" >&2
    exit 1
fi
echo "PASS: Blender agrees with our FK within $CLIENT_TOL_MM mm on $n clips (our canonical rig + real clips)"
