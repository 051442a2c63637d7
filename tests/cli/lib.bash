# Shared set-up of the CLI tests (sourced, not a test itself: ctest runs *.sh).
#   source "$(dirname "${BASH_SOURCE[0]}")/lib.bash" NAME
# gives POISE (the binary), DATA (../shared/data), SRC (the source tree), PY
# (Debian's Python, for reading JSON reports), a fresh scratch directory T, and
# the counters `checks`/`fails` with ok (count a check) and fail MESSAGE, and
# synth_and_track (below) for the tests that start from a rendered scene.
set -u
POISE=${POISE_BIN:?run through ctest}
DATA=${POISE_DATA:?}
SRC=${POISE_SOURCE_DIR:?}
TEST_NAME=${1:?lib.bash needs the test name}
T=${POISE_TMP:?}/$TEST_NAME
PY=/usr/bin/python3
rm -rf "$T" && mkdir -p "$T"
fails=0
checks=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
ok() { checks=$((checks + 1)); }

# synth_and_track SCENE "SYNTH_OPTIONS" "TRACK_OPTIONS" VIDEO...: renders
# data-synthetic/scenes/SCENE.json into $S (set by the caller) without
# calibration images, then tracks the named videos of $S (cam0, front, ...)
# into $S/tracks.csv, with the options as given (word-split). The commands'
# output is printed; if either fails the test reports it and ends.
synth_and_track() {
    local scene=$1 synth_opts=$2 track_opts=$3 v
    shift 3
    local videos=()
    for v in "$@"; do videos+=("$S/$v.avi"); done
    # shellcheck disable=SC2086 # the options are word lists
    if ! "$POISE" synth "$SRC/data-synthetic/scenes/$scene.json" -o "$S" $synth_opts \
        --no-calibration >"$T/synth.out" 2>"$T/synth.err" ||
        ! "$POISE" track --rig "$S/rig.json" "${videos[@]}" $track_opts -o "$S/tracks.csv" \
            >"$T/track.out" 2>"$T/track.err"; then
        fail "synth/track: $(cat "$T/synth.err" "$T/track.err" 2>/dev/null)"
        echo "$TEST_NAME: $checks passed, $fails failed"
        exit 1
    fi
    cat "$T/synth.out" "$T/track.out"
}
