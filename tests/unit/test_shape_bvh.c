/* The canonical BVH rig: solved poses -> clip -> BVH file -> clip -> poses gives
 * the same joint positions (every joint and end site within 1e-6 m), the rig has
 * the documented layout, the body's proportions read back, and a non-canonical
 * clip is refused by name. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/bvh.h"
#include "poise/canonical_bvh.h"
#include "poise/shape_set.h"
#include "poise/shape_solver.h"

int main(void) {
    poise_error err;
    poise_body body;
    poise_body_init(&body, 1.68, &err);
    /* Three distinct solved poses: recoil, beauty line with a reach, posture. */
    poise_pose poses[3];
    const char *sets[3] = {"recoil", "beauty-line", "posture"};
    const double intens[3] = {1.2, -1.0, -1.3};
    for (int k = 0; k < 3; k++) {
        poise_shape_set set;
        poise_shape_params base, q;
        poise_shape_params_default(&body, &base);
        if (k == 1)
            base.reach[POISE_RIGHT].active = 1,
            base.reach[POISE_RIGHT].target = poise_v3(-0.3, 1.1, 0.5);
        poise_shape_set_builtin(sets[k], &set, &err);
        poise_shape_vector v;
        poise_vec3 obj = poise_v3(-0.6, 1.3, 0.7);
        poise_shape_set_eval(&set, intens[k], &obj, base.feet, &v, &err);
        poise_shape_vector_apply(&v, &base, &q);
        poise_shape_result r;
        CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) == 0, "%s", err.message);
        poses[k] = r.pose;
    }
    const char *tmp = check_env("POISE_TMP");
    const char *path = check_path(tmp, "canonical_roundtrip.bvh");
    CHECK(poise_canonical_bvh_write(path, &body, poses, 3, 1.0 / 30, &err) == 0, "%s", err.message);
    poise_clip clip;
    CHECK(poise_bvh_read(path, NULL, &clip, &err) == 0, "%s", err.message);
    CHECK(clip.njoints == POISE_JOINT_COUNT + POISE_END_COUNT, "19 joints + 5 end sites (%d)",
          clip.njoints);
    CHECK(clip.nchannels == 6 + 3 * (POISE_JOINT_COUNT - 1), "pelvis 6 channels, 3 per joint (%d)",
          clip.nchannels);
    int only_root_pos = 1;
    for (int j = 0; j < clip.njoints; j++)
        for (int c = 0; c < clip.joints[j].nchannels; c++)
            if (clip.joints[j].channels[c] <= POISE_CH_ZPOS && j != 0) only_root_pos = 0;
    CHECK(only_root_pos && !strcmp(clip.joints[0].name, "pelvis"),
          "only the pelvis has position channels");
    CHECK(poise_clip_find_joint(&clip, "head_top") >= 0 &&
              poise_clip_find_joint(&clip, "toe_r") >= 0,
          "end sites");
    poise_pose back[3];
    CHECK(poise_canonical_poses(&clip, back, &err) == 0, "%s", err.message);
    double worst = 0, worst_angle = 0;
    for (int k = 0; k < 3; k++) {
        poise_fk a, b;
        poise_fk_compute(&body, &poses[k], &a);
        poise_fk_compute(&body, &back[k], &b);
        for (int j = 0; j < POISE_JOINT_COUNT; j++)
            worst = fmax(worst, poise_v3_dist(a.joint[j].pos, b.joint[j].pos));
        for (int e = 0; e < POISE_END_COUNT; e++)
            worst = fmax(worst, poise_v3_dist(a.end[e], b.end[e]));
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            worst_angle = fmax(worst_angle, fabs(poses[k].angle[i] - back[k].angle[i]));
    }
    check_note("canonical BVH round trip of 3 solved poses: positions within %.2e m, angles within "
               "%.2e rad",
               worst, worst_angle);
    CHECK(worst < 1e-6, "positions survive the round trip (%g m)", worst);
    CHECK(worst_angle < 1e-6, "angles survive the round trip (%g rad)", worst_angle);
    /* Proportions back from the file: every offset and end offset of the body
     * (1.68 m, so not poise_body_init's default 1.7), its height and mass. */
    poise_body got;
    CHECK(poise_canonical_body(&clip, &got, &err) == 0, "%s", err.message);
    double off_err = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        off_err = fmax(off_err, poise_v3_dist(got.offset[j], body.offset[j]));
    for (int e = 0; e < POISE_END_COUNT; e++)
        off_err = fmax(off_err, poise_v3_dist(got.end_offset[e], body.end_offset[e]));
    check_note("body from the canonical BVH: offsets within %.2e m, height %.6f m (body %.6f)",
               off_err, got.height, body.height);
    CHECK(off_err < 1e-9, "offsets read back (%g m)", off_err);
    CHECK(fabs(got.height - poise_body_rest_height(&body)) < 1e-9, "height from the rest pose");
    poise_fk fa, fb;
    poise_pose rest;
    poise_pose_rest(&body, &rest);
    poise_fk_compute(&body, &rest, &fa);
    poise_fk_compute(&got, &rest, &fb);
    CHECK(poise_v3_dist(poise_body_com(&body, &fa), poise_body_com(&got, &fb)) < 1e-9,
          "same mass model (rest COM)");
    /* A clip missing a canonical joint is refused by name. */
    free(clip.joints[4].name); /* joint 4 is head */
    clip.joints[4].name = malloc(8);
    strcpy(clip.joints[4].name, "Spine2");
    CHECK(poise_canonical_poses(&clip, back, &err) != 0 && strstr(err.message, "head"),
          "non-canonical clip: %s", err.message);
    poise_clip_free(&clip);
    return check_done();
}
