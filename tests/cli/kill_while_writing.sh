#!/usr/bin/env bash
# A command killed while it writes leaves the old output intact (DESIGN.md:
# "a failed run never leaves a half-written BVH over a good one").
#
# For `poise convert` (one BVH written with poise_atomic_write) and `poise synth`
# (videos and the corner CSV written frame by frame through temporaries):
#  1. write a good OUT and keep a copy;
#  2. start the command again on a bigger job writing over OUT, wait until its
#     temporary file exists and holds data, kill -9 it;
#  3. check OUT is byte-identical to the copy, the killed run's temporary is the
#     only one left, and a later clean run succeeds, replaces OUT with the right
#     bytes and leaves no temporary of its own.
# Killed runs' temporaries stay behind (SIGKILL cannot be caught); a later run
# does not delete them because it cannot tell a dead writer's file from a live
# concurrent one (docs/hardening.md). convert is also killed by the kernel at a
# fixed size (ulimit -f, SIGXFSZ), which proves the temporary was cut mid-write.
set -euo pipefail
: "${POISE_BIN:?}" "${POISE_TMP:?}" "${POISE_SOURCE_DIR:?}" "${POISE_DATA:?}"
T=$POISE_TMP/kill_while_writing
rm -rf "$T" && mkdir -p "$T"
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }

# Waits until FILE exists and is not empty while PID runs, then kills PID with
# SIGKILL. Returns 1 if PID finished first (the job was too small to catch).
kill_when_written() {
    local pid=$1 file=$2
    while kill -0 "$pid" 2>/dev/null && [ ! -s "$file" ]; do :; done
    if [ ! -s "$file" ]; then return 1; fi
    kill -9 "$pid" 2>/dev/null || return 1
    wait "$pid" 2>/dev/null && return 1 # it exited normally before the signal
    return 0
}

# ---------- poise convert ----------
src=$POISE_DATA/cmu-bvh11/resources/scaled_131_01.bvh
[ -f "$src" ] || fail "missing $src"
# big input: the clip's motion rows repeated 20 times (~20k frames, ~19 MB)
motion=$(grep -n -m1 '^MOTION' "$src" | cut -d: -f1)
frames=$(grep -m1 '^Frames:' "$src" | awk '{print $2}')
{
    head -n "$motion" "$src"
    echo "Frames: $((frames * 20))"
    grep -m1 '^Frame Time:' "$src"
    rows=$(mktemp "$T/rows.XXXX")
    tail -n +"$((motion + 3))" "$src" > "$rows"
    for _ in $(seq 20); do cat "$rows"; done
    rm -f "$rows"
} > "$T/big.bvh"
"$POISE_BIN" convert "$src" -o "$T/out.bvh" 2>/dev/null
cp "$T/out.bvh" "$T/good.bvh"
"$POISE_BIN" convert "$T/big.bvh" -o "$T/ref-big.bvh" 2>/dev/null # what OUT becomes
cmp -s "$T/good.bvh" "$T/ref-big.bvh" && fail "the big job must write different bytes"
ok "convert: good OUT $(stat -c %s "$T/good.bvh") bytes, big job writes $(stat -c %s "$T/ref-big.bvh") bytes"

caught=0
for attempt in 1 2 3; do
    "$POISE_BIN" convert "$T/big.bvh" -o "$T/out.bvh" 2>/dev/null &
    pid=$!
    if kill_when_written "$pid" "$T/out.bvh.tmp.$pid"; then
        caught=1
        break
    fi
    # finished before we saw its temporary: OUT is now the big result; restore
    wait "$pid" 2>/dev/null || true
    cp "$T/good.bvh" "$T/out.bvh"
done
[ "$caught" = 1 ] || fail "convert finished three times before its temporary could be caught"
tmpsize=$(stat -c %s "$T/out.bvh.tmp.$pid")
cmp -s "$T/out.bvh" "$T/good.bvh" || fail "convert killed mid-write changed OUT"
ok "convert: kill -9 with $tmpsize bytes in out.bvh.tmp.$pid: OUT byte-identical"

# deterministic mid-write: the kernel stops the write at 1 MiB (SIGXFSZ)
set +e
(ulimit -f 1024 && exec "$POISE_BIN" convert "$T/big.bvh" -o "$T/out.bvh") 2>/dev/null &
xpid=$!
wait "$xpid"
xrc=$?
set -e
[ "$xrc" -gt 128 ] || fail "convert under ulimit -f exited $xrc, expected death by signal"
xsize=$(stat -c %s "$T/out.bvh.tmp.$xpid" 2>/dev/null || echo 0)
[ "$xsize" -eq 1048576 ] || fail "expected a 1 MiB cut temporary, found $xsize bytes"
cmp -s "$T/out.bvh" "$T/good.bvh" || fail "convert cut at 1 MiB changed OUT"
ok "convert: killed by SIGXFSZ (exit $xrc) with the temporary cut at $xsize bytes: OUT byte-identical"

# a later clean run works and leaves no temporary of its own
"$POISE_BIN" convert "$T/big.bvh" -o "$T/out.bvh" 2>/dev/null &
cpid=$!
wait "$cpid" || fail "clean convert after the kills failed"
cmp -s "$T/out.bvh" "$T/ref-big.bvh" || fail "clean convert wrote the wrong bytes"
[ ! -e "$T/out.bvh.tmp.$cpid" ] || fail "clean convert left its temporary"
left=$(ls "$T" | grep -c '^out\.bvh\.tmp\.' || true)
[ "$left" = 2 ] || fail "expected the 2 killed runs' temporaries, found $left"
ok "convert: clean run replaced OUT with the right bytes; only the 2 killed runs' temporaries remain"
rm -f "$T"/big.bvh "$T"/ref-big.bvh "$T"/out.bvh* "$T"/good.bvh

# ---------- poise synth ----------
scene=$POISE_SOURCE_DIR/data-synthetic/scenes/mono.json
S=$T/synth
"$POISE_BIN" synth "$scene" -o "$S" --frames 4 --no-calibration 2>/dev/null
(cd "$S" && md5sum front.avi truth_corners.csv > "$T/good.md5")
caught=0
for attempt in 1 2 3; do
    "$POISE_BIN" synth "$scene" -o "$S" --frames 90 --no-calibration --threads 1 2>/dev/null &
    pid=$!
    if kill_when_written "$pid" "$S/front.avi.tmp$pid.avi"; then
        caught=1
        break
    fi
    wait "$pid" 2>/dev/null || true
    "$POISE_BIN" synth "$scene" -o "$S" --frames 4 --no-calibration 2>/dev/null
done
[ "$caught" = 1 ] || fail "synth finished three times before its video temporary could be caught"
vsize=$(stat -c %s "$S/front.avi.tmp$pid.avi")
(cd "$S" && md5sum -c --quiet "$T/good.md5" >/dev/null 2>&1) || fail "synth killed mid-video changed the old video or CSV"
# files finished before the kill are the new run's, complete (never partial)
grep -q '^Frames: 90$' "$S/truth.bvh" || fail "truth.bvh is neither the old nor a complete new file"
"$POISE_BIN" info "$S/truth.bvh" > /dev/null 2>&1 || fail "truth.bvh after the kill does not read"
ok "synth: kill -9 with $vsize bytes in front.avi.tmp$pid.avi: front.avi and truth_corners.csv byte-identical, truth.bvh complete"

"$POISE_BIN" synth "$scene" -o "$S" --frames 6 --no-calibration 2>/dev/null &
cpid=$!
wait "$cpid" || fail "clean synth after the kill failed"
(cd "$S" && md5sum -c --quiet "$T/good.md5" >/dev/null 2>&1) && fail "clean synth did not replace the video"
grep -q '^Frames: 6$' "$S/truth.bvh" || fail "clean synth wrote the wrong truth.bvh"
ls "$S" | grep -q "tmp$cpid" && fail "clean synth left a temporary"
ok "synth: clean run replaced the outputs (6 frames) and left no temporary; killed run's leftovers: $(ls "$S" | grep -c tmp || true)"
rm -rf "$T"
echo "kill_while_writing: all checks passed"
