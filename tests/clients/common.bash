# Shared by the client tests (tests/clients/threejs.sh, blender.sh); sourced, not run.
# Provides: client_missing, client_prepare (our FK + our written file per clip),
# CLIENT_CLIPS (the sample), CLIENT_WORK (scratch directory), CLIENT_JSON (the
# bvh_positions outputs, one per clip), CLIENT_TOL_MM.

CLIENT_TOL_MM=0.1

# Exit code ctest reads as "skipped" (SKIP_RETURN_CODE in tests/CMakeLists.txt).
CLIENT_SKIP=77

# A client that is genuinely not installed: skip outside CI, fail in CI (CI=true),
# where the set-up must have installed it.
client_missing() {
    if [ "${CI:-}" = true ]; then
        echo "FAIL: $1 is missing (CI=true: scripts/setup.sh must install it)" >&2
        exit 1
    fi
    echo "SKIP: $1 is missing (run scripts/setup.sh to install it)"
    exit "$CLIENT_SKIP"
}

: "${POISE_DATA:?run through ctest (POISE_DATA not set)}"
: "${POISE_TMP:?run through ctest (POISE_TMP not set)}"
: "${POISE_BIN:?run through ctest (POISE_BIN not set)}"

# The helper is built by tests/clients/CMakeLists.txt next to the build's tools/.
CLIENT_HELPER_DIR="${POISE_CLIENT_HELPERS:-$(dirname "$POISE_BIN")/../tests/clients}"
CLIENT_HELPER="$CLIENT_HELPER_DIR/bvh_positions"
CLIENT_CANONICAL="$CLIENT_HELPER_DIR/canonical_rig"

# The sample: real clips covering the rigs and quirks in ../shared/data.
CLIENT_CLIPS=(
    # Bandai Namco: 6 channels on every joint (ZXY), cm; Hips, not the root,
    # carries the travel; the other position channels are constant
    bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh
    # Bandai, non-zero End Sites
    bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_bow_normal_001.bvh
    # CMU 3dsMax-friendly: mixed rotation orders in one file, CMU units
    cmu-bvh11/resources/131_01.bvh
    # the same clip in metres
    cmu-bvh11/resources/scaled_131_01.bvh
    # CMU MotionBuilder-friendly skeleton, all ZYX
    assimp-testmodels/test/models/BVH/01_01.bvh
    # Mixamo: names with ':', an end joint with channels
    bvh-python/tests/test_freebvh.bvh
    # Biovision-style names, blank lines in HIERARCHY, 2 frames
    bvhio/bvhio/tests/example.bvh
)

CLIENT_WORK="$POISE_TMP/clients-$CLIENT_NAME"
CLIENT_JSON=()

# Writes our canonical rig (canonical_rig), then reads it and each sample clip
# with our reader, writes it with our writer into CLIENT_WORK and records our FK
# at CLIENT_SAMPLES frames (default 6).
client_prepare() {
    local helper
    for helper in "$CLIENT_HELPER" "$CLIENT_CANONICAL"; do
        [ -x "$helper" ] || {
            echo "FAIL: test helper $helper not built" >&2
            exit 1
        }
    done
    rm -rf "$CLIENT_WORK"
    mkdir -p "$CLIENT_WORK/src"
    "$CLIENT_CANONICAL" "$CLIENT_WORK/src/canonical_rig.bvh" || {
        echo "FAIL: canonical_rig could not write our rig" >&2
        exit 1
    }
    local clip name
    for clip in "$CLIENT_WORK/src/canonical_rig.bvh" "${CLIENT_CLIPS[@]/#/$POISE_DATA/}"; do
        name="$(basename "$clip" .bvh)"
        if ! "$CLIENT_HELPER" "$clip" "$CLIENT_WORK/$name.bvh" \
            --samples "${CLIENT_SAMPLES:-6}" >"$CLIENT_WORK/$name.json"; then
            echo "FAIL: our reader/writer failed on $clip" >&2
            exit 1
        fi
        CLIENT_JSON+=("$CLIENT_WORK/$name.json")
    done
}
