/* libFuzzer harness for rig-map files (poise_rigmap_parse, core/poise/rigmap.h).
 *
 * A map file only means something against a clip: the first input byte picks
 * one of two built-in rigmap_clips (the canonical rig of poise/canonical_bvh.h, and the
 * CMU 131_01 hierarchy of rigmap_clip_cmu.h), the rest is the file. Contract
 * checked on every input: a failure names the input and leaves the map
 * untouched; a success passes poise_rigmap_check, every mapped entry indexes the
 * clip, and the height estimate does not crash. */
#include "fuzz_util.h"
#include "poise/bvh.h"
#include "poise/canonical_bvh.h"
#include "poise/rigmap.h"
#include "rigmap_clip_cmu.h"

static poise_clip rigmap_clips[2];

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    poise_body body;
    poise_pose rest;
    poise_error err;
    if (poise_body_init(&body, 1.75, &err)) abort();
    poise_pose_rest(&body, &rest);
    if (poise_canonical_clip(&body, &rest, 1, 1.0 / 30, POISE_UNIT_CM, &rigmap_clips[0], &err))
        abort();
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    if (poise_bvh_parse(cmu_hierarchy_bvh, sizeof cmu_hierarchy_bvh - 1, "cmu", &ro,
                        &rigmap_clips[1], &err))
        abort();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    const poise_clip *clip = &rigmap_clips[data[0] & 1];
    poise_rigmap map, before;
    poise_rigmap_clear(&map);
    map.source[0] = 12345; /* a sentinel: failure must leave the map untouched */
    before = map;
    poise_error err;
    if (poise_rigmap_parse((const char *)data + 1, size - 1, "fuzz.json", clip, &map, &err)) {
        fuzz_check_error(&err, "fuzz.json");
        if (memcmp(map.source, before.source, sizeof map.source) || map.method != before.method)
            abort();
        return 0;
    }
    if (poise_rigmap_check(clip, &map, &err)) abort();
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        if (map.source[t] != POISE_RIGMAP_NONE &&
            (map.source[t] < 0 || map.source[t] >= clip->njoints))
            abort();
    poise_rigmap_height h;
    poise_rigmap_height_m(clip, &map, &h, &err);
    return 0;
}
