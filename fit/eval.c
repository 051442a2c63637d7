/* poise_eval_poses: position and angle errors of a fitted motion against the
 * truth (fit/poise/fit.h). */
#include <math.h>
#include <string.h>

#include "poise/fit.h"

int poise_eval_poses(const poise_body *truth_body, const poise_pose *truth,
                     const poise_body *test_body, const poise_pose *test, int n,
                     poise_eval_result *out, double *frame_mm, poise_error *err) {
    memset(out, 0, sizeof *out);
    if (n < 1) return poise_error_set(err, "eval: no frames to compare");
    double pt_sum[POISE_RIGMAP_TARGET_COUNT] = {0}, ang_sq[POISE_JOINT_COUNT] = {0};
    double all = 0, all_ang = 0, root_pos = 0, mx = 0, seg_sq = 0;
    long nseg = 0;
    for (int f = 0; f < n; f++) {
        poise_fk a, b;
        poise_fk_compute(truth_body, &truth[f], &a);
        poise_fk_compute(test_body, &test[f], &b);
        double frame_sum = 0;
        for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
            poise_vec3 pa = t < POISE_JOINT_COUNT ? a.joint[t].pos : a.end[t - POISE_JOINT_COUNT];
            poise_vec3 pb = t < POISE_JOINT_COUNT ? b.joint[t].pos : b.end[t - POISE_JOINT_COUNT];
            double d = 1e3 * poise_v3_dist(pa, pb);
            pt_sum[t] += d;
            all += d, frame_sum += d;
            if (d > mx) mx = d;
        }
        if (frame_mm) frame_mm[f] = frame_sum / POISE_RIGMAP_TARGET_COUNT;
        for (int t = 1; t < POISE_RIGMAP_TARGET_COUNT; t++) {
            int e = t - POISE_JOINT_COUNT;
            int q = t < POISE_JOINT_COUNT ? poise_joint_parent(t) : poise_end_site_parent(e);
            poise_vec3 pa = t < POISE_JOINT_COUNT ? a.joint[t].pos : a.end[e];
            poise_vec3 pb = t < POISE_JOINT_COUNT ? b.joint[t].pos : b.end[e];
            poise_vec3 da = poise_v3_sub(pa, a.joint[q].pos), db = poise_v3_sub(pb, b.joint[q].pos);
            double la = poise_v3_norm(da), lb = poise_v3_norm(db);
            if (la < 1e-3 || lb < 1e-3) continue;
            double c = poise_v3_dot(da, db) / (la * lb);
            double ang = acos(c > 1 ? 1 : c < -1 ? -1 : c) / POISE_DEG;
            seg_sq += ang * ang;
            nseg++;
        }
        root_pos += 1e3 * poise_v3_dist(truth[f].root_pos, test[f].root_pos);
        for (int j = 0; j < POISE_JOINT_COUNT; j++) {
            double ang = poise_quat_angle_between(poise_pose_joint_rotation(&truth[f], j),
                                                  poise_pose_joint_rotation(&test[f], j)) /
                         POISE_DEG;
            ang_sq[j] += ang * ang;
            if (j != POISE_PELVIS) all_ang += ang * ang;
        }
    }
    out->nframes = n;
    out->mpjpe_mm = all / ((double)n * POISE_RIGMAP_TARGET_COUNT);
    out->max_error_mm = mx;
    out->angle_rms_deg = sqrt(all_ang / ((double)n * (POISE_JOINT_COUNT - 1)));
    out->segment_dir_rms_deg = nseg ? sqrt(seg_sq / nseg) : 0;
    out->root_pos_mm = root_pos / n;
    out->root_angle_deg = sqrt(ang_sq[POISE_PELVIS] / n);
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        out->point_mm[t] = pt_sum[t] / n;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        out->joint_angle_deg[j] = sqrt(ang_sq[j] / n);
    return 0;
}
