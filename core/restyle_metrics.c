/* Report figures of a restyle: foot slide per contact phase, COM error, reach
 * error, pops (poise/restyle.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "restyle_internal.h"

/* Rotation vector of a unit quaternion (shortest arc). */
static poise_vec3 quat_log(poise_quat q) {
    if (q.w < 0) q.w = -q.w, q.x = -q.x, q.y = -q.y, q.z = -q.z;
    double s = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (s < 1e-15) return poise_v3(2 * q.x, 2 * q.y, 2 * q.z);
    double k = 2 * atan2(s, q.w) / s;
    return poise_v3(k * q.x, k * q.y, k * q.z);
}

double poise_joint_accel(const poise_pose *poses, int n, int f, int j, double dt) {
    if (f < 1 || f > n - 2) return 0;
    poise_quat a = poise_pose_joint_rotation(&poses[f - 1], j);
    poise_quat b = poise_pose_joint_rotation(&poses[f], j);
    poise_quat c = poise_pose_joint_rotation(&poses[f + 1], j);
    poise_vec3 w0 = quat_log(poise_quat_mul(b, poise_quat_conj(a)));
    poise_vec3 w1 = quat_log(poise_quat_mul(c, poise_quat_conj(b)));
    return poise_v3_norm(poise_v3_sub(w1, w0)) / (dt * dt);
}

double poise_trunk_flexion_deg(const poise_body *body, const poise_pose *pose) {
    poise_fk fk;
    poise_fk_compute(body, pose, &fk);
    poise_vec3 d = poise_v3_sub(fk.joint[POISE_NECK].pos, fk.joint[POISE_PELVIS].pos);
    poise_vec3 ex, ez;
    rs_heading(pose, &ex, &ez);
    return atan2(poise_v3_dot(d, ez), d.y) / POISE_DEG;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Frames inside (or one frame around) a blend of the edit. */
static void mark_blending(const rs_ctx *c, unsigned char *blend) {
    const poise_edit *e = c->edit;
    for (int f = 0; f < c->n; f++) {
        int b = 0;
        for (int l = 0; l < e->nlayers && !b; l++)
            b = poise_curve_moving(&e->layer[l].intensity, f);
        for (int r = 0; r < e->nreach && !b; r++) {
            double w0 = poise_window_weight(&e->reach[r].window, f - 1);
            double w1 = poise_window_weight(&e->reach[r].window, f);
            double w2 = poise_window_weight(&e->reach[r].window, f + 1);
            b = !(w0 == w1 && w1 == w2);
        }
        for (int g = 0; g < e->ngaze && !b; g++) {
            double w0 = poise_window_weight(&e->gaze[g].window, f - 1);
            double w1 = poise_window_weight(&e->gaze[g].window, f);
            double w2 = poise_window_weight(&e->gaze[g].window, f + 1);
            b = !(w0 == w1 && w1 == w2);
        }
        blend[f] = (unsigned char)b;
    }
}

void rs_metrics(const rs_ctx *c, poise_restyle_result *r) {
    const poise_body *b = c->body;
    const int n = c->n;
    /* Foot slide per contact phase, beyond the source's own. */
    for (int i = 0; i < r->contacts.nphases; i++) {
        const poise_contact_phase *ph = &r->contacts.phases[i];
        double fl = r->contacts.floor_y, h = c->opt.contacts.height_on;
        double src = poise_contact_phase_slide(b, c->base, ph, fl, h);
        double out = poise_contact_phase_slide(b, r->poses, ph, fl, h);
        r->foot_slide_source_max_mm = fmax(r->foot_slide_source_max_mm, src * 1000);
        r->foot_slide_max_mm = fmax(r->foot_slide_max_mm, (out - src) * 1000);
    }
    /* COM error where the target lies in the support polygon of the planted feet. */
    for (int f = 0; f < n; f++) {
        int contact[2] = {r->contacts.planted[2 * f], r->contacts.planted[2 * f + 1]};
        if (!contact[0] && !contact[1]) continue;
        poise_fk fk;
        poise_fk_compute(b, &r->poses[f], &fk);
        poise_xform feet[2] = {fk.joint[POISE_ANKLE_L], fk.joint[POISE_ANKLE_R]};
        if (poise_balance_support_distance(b, feet, contact, r->com_target[f]) >= 0) continue;
        r->target_inside[f] = 1;
        poise_vec3 com = poise_body_com(b, &fk);
        double e = hypot(com.x - r->com_target[f].x, com.z - r->com_target[f].y);
        r->com_error_max_m = fmax(r->com_error_max_m, e);
    }
    for (int i = 0; i < 2 * n; i++)
        if (!isnan(r->reach_error[i]))
            r->reach_error_max_m = fmax(r->reach_error_max_m, r->reach_error[i]);

    /* Pops: accelerations above pop_factor x the source's 99th percentile (per
     * joint, floored), outside blend windows. */
    mark_blending(c, r->blending);
    if (n < 3) return;
    double bound[POISE_JOINT_COUNT];
    double *acc = malloc(sizeof(double) * (size_t)(n - 2));
    if (!acc) return;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        for (int f = 1; f <= n - 2; f++)
            acc[f - 1] = poise_joint_accel(c->base, n, f, j, c->frame_time);
        qsort(acc, (size_t)(n - 2), sizeof *acc, cmp_double);
        double p99 = acc[(int)floor(0.99 * (n - 3))];
        bound[j] = c->opt.pop_factor * fmax(p99, c->opt.pop_floor);
    }
    free(acc);
    for (int f = 1; f <= n - 2; f++) {
        if (r->blending[f]) continue;
        int pop = 0, spop = 0;
        for (int j = 0; j < POISE_JOINT_COUNT; j++) {
            double a = poise_joint_accel(r->poses, n, f, j, c->frame_time);
            double s = poise_joint_accel(c->base, n, f, j, c->frame_time);
            r->accel_ratio_max = fmax(r->accel_ratio_max, a / bound[j]);
            /* The source's own spikes are not ours: a pop is an acceleration
             * above the bound that the restyle made larger than the source's. */
            pop |= a > bound[j] && a > 1.25 * s;
            spop |= s > bound[j];
        }
        r->pops += pop;
        r->source_pops += spop;
    }
}
