/* libFuzzer harness for the canonical BVH reader (poise_canonical_poses,
 * core/poise/canonical_bvh.h): BVH text -> clip (poise_bvh_parse) -> poses of the
 * canonical canon_body, as `poise restyle`, `poise render` and `poise eval` read
 * canonical clips.
 *
 * Contract checked on every input the BVH reader accepts: poise_canonical_poses
 * fails naming a joint (when the rig is not canonical) or gives finite poses;
 * those poses written back as a canonical clip (poise_canonical_clip) read back
 * to poses with the same joint and end-site world positions (1e-6 m plus the
 * rounding of a large root position), i.e. reading is a projection: a second
 * pass changes nothing. */
#include "fuzz_util.h"
#include "poise/bvh.h"
#include "poise/canonical_bvh.h"

static poise_body canon_body;

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    if (poise_body_init(&canon_body, 1.75, NULL)) abort();
    return 0;
}

static int canon_finite_pose(const poise_pose *p) {
    if (!fuzz_finite3(p->root_pos.x, p->root_pos.y, p->root_pos.z)) return 0;
    if (!isfinite(p->root_rot.w) || !fuzz_finite3(p->root_rot.x, p->root_rot.y, p->root_rot.z))
        return 0;
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        if (!isfinite(p->angle[i])) return 0;
    return 1;
}

static void canon_same_world(const poise_pose *a, const poise_pose *b) {
    poise_fk fa, fb;
    poise_fk_compute(&canon_body, a, &fa);
    poise_fk_compute(&canon_body, b, &fb);
    double r = fabs(a->root_pos.x) + fabs(a->root_pos.y) + fabs(a->root_pos.z);
    double tol = 1e-6 + 1e-12 * r;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        if (poise_v3_dist(fa.joint[j].pos, fb.joint[j].pos) > tol) abort();
    for (int e = 0; e < POISE_END_COUNT; e++)
        if (poise_v3_dist(fa.end[e], fb.end[e]) > tol) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.max_frames = 2000; /* the BVH reader's own limits are fuzzed by fuzz_bvh */
    poise_clip clip;
    poise_error err;
    if (poise_bvh_parse((const char *)data, size, "fuzz.bvh", &ro, &clip, &err)) return 0;
    int n = clip.nframes;
    poise_pose *poses = calloc((size_t)(n > 0 ? n : 1), sizeof *poses);
    poise_pose *again = calloc((size_t)(n > 0 ? n : 1), sizeof *again);
    if (!poses || !again) abort();
    if (poise_canonical_poses(&clip, poses, &err)) {
        if (!err.message[0] || strchr(err.message, '\n')) abort();
    } else if (n > 0) {
        for (int f = 0; f < n; f++)
            if (!canon_finite_pose(&poses[f])) abort();
        poise_clip back;
        if (poise_canonical_clip(&canon_body, poses, n, clip.frame_time, POISE_UNIT_CM, &back,
                                 &err))
            abort();
        if (poise_canonical_poses(&back, again, &err)) abort();
        for (int f = 0; f < n; f++)
            canon_same_world(&poses[f], &again[f]);
        poise_clip_free(&back);
    }
    free(poses);
    free(again);
    poise_clip_free(&clip);
    return 0;
}
