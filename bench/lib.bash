# Shared by bench/fit_tracks_*.sh (sourced): the poise binary and work
# directory from the arguments, a scene synthesised and tracked once, and a
# timed run.
#
#   source "$(dirname "$0")/lib.bash" DEFAULT_WORK_DIR "$@"   # sets here, P, W
#   bench_scene SCENE FPS TRACK_OPTIONS...                    # sets S = $W/SCENE
#   t=$(bench_time ERR_FILE poise-arguments...) || exit 1     # "wall user sys"
here=$(cd "$(dirname "${BASH_SOURCE[1]}")" && pwd)
P=${2:-${POISE_BIN:-$here/../build/tools/poise}}
W=${3:-$1}
mkdir -p "$W"

# Renders data-synthetic/scenes/SCENE.json at FPS (no calibration sequences)
# and tracks every camera's video with TRACK_OPTIONS into $W/SCENE, unless a
# tracks.csv is there already (kept for re-runs: the render takes minutes).
bench_scene() {
    local scene=$1 fps=$2
    shift 2
    S=$W/$scene
    [ -s "$S/tracks.csv" ] && return 0
    echo "synthesising and tracking $scene at $fps frames/s into $S"
    "$P" synth "$here/../data-synthetic/scenes/$scene.json" -o "$S" --fps "$fps" \
        --no-calibration >"$W/synth.log" 2>&1 || { cat "$W/synth.log"; exit 1; }
    local cams
    cams=$(/usr/bin/python3 -c 'import json, sys; print(" ".join(c["name"] for c in json.load(open(sys.argv[1]))["cameras"]))' "$S/rig.json")
    local videos=()
    for c in $cams; do videos+=("$S/$c.avi"); done
    "$P" track --rig "$S/rig.json" "${videos[@]}" "$@" -o "$S/tracks.csv" >"$W/track.log" 2>&1 ||
        { cat "$W/track.log"; exit 1; }
}

# Runs poise with the arguments (stdout discarded, stderr to ERR_FILE) and
# prints "wall user sys" seconds; on failure prints ERR_FILE and fails.
bench_time() {
    local err=$1
    shift
    local TIMEFORMAT="%R %U %S"
    { time "$P" "$@" >/dev/null 2>"$err"; } 2>&1 || { cat "$err" >&2; return 1; }
}
