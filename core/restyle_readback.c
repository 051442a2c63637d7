/* Exaggeration read-back: each base pose back into the solver's parameters
 * (poise/restyle.h "Exaggeration"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poise/torso.h"
#include "restyle_internal.h"

static const int spine_joint[POISE_SPINE_JOINTS] = {POISE_ABDOMEN, POISE_CHEST, POISE_NECK,
                                                    POISE_HEAD};

static int spine_dof(int j, int axis) {
    return poise_joint_first_dof(spine_joint[j]) - 6 + axis;
}

/* Least-squares x[j] ~ a W[j] over the spine joints first..3 for the class's
 * weights W in a plane; returns the residual sum of squares. */
static double fit_weights(const double x[4], poise_spine_plane plane, int cls, int first,
                          double *a) {
    double num = 0, den = 0;
    for (int j = first; j < 4; j++) {
        double w = poise_spine_weight(plane, (poise_spine_class)cls, j);
        num += x[j] * w, den += w * w;
    }
    *a = den > 0 ? num / den : 0;
    double r = 0;
    for (int j = first; j < 4; j++) {
        double e = x[j] - *a * poise_spine_weight(plane, (poise_spine_class)cls, j);
        r += e * e;
    }
    return r;
}

/* Sagittal fit x ~ a W + b e_abdomen: b absorbs the abdomen, a fits the rest. */
static double fit_sagittal(const double x[4], int cls, double *a, double *b) {
    double r = fit_weights(x, POISE_PLANE_SAGITTAL, cls, 1, a);
    *b = x[0] - *a * poise_spine_weight(POISE_PLANE_SAGITTAL, (poise_spine_class)cls, 0);
    return r;
}

static double fit_coronal(const double z[4], int cls, double *a) {
    return fit_weights(z, POISE_PLANE_CORONAL, cls, 0, a);
}

static void spine_values(const poise_pose *p, int axis, double out[4]) {
    for (int j = 0; j < 4; j++)
        out[j] = p->angle[spine_dof(j, axis)];
}

static const int collar_dofs[4] = {POISE_DOF_COLLAR_L_Y - 6, POISE_DOF_COLLAR_L_Z - 6,
                                   POISE_DOF_COLLAR_R_Y - 6, POISE_DOF_COLLAR_R_Z - 6};

/* Torso DOFs the parameters act on (spine XYZ, collar YZ): 16 indices. */
static int torso_dofs(int out[16]) {
    int k = 0;
    for (int j = 0; j < 4; j++)
        for (int a = 0; a < 3; a++)
            out[k++] = spine_dof(j, a);
    for (int i = 0; i < 4; i++)
        out[k++] = collar_dofs[i];
    return k;
}

/* Support centre: the mean monitor point of each foot, weighted by contact. */
static poise_vec2 support_centre(const poise_fk *fk, const double weight[2], int support) {
    double x = 0, z = 0, wsum = 0;
    for (int s = 0; s < 2; s++) {
        double w = weight[0] + weight[1] > 0 ? weight[s] : s == support;
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            x += w * fk->monitor[s][m].x, z += w * fk->monitor[s][m].z, wsum += w;
    }
    return (poise_vec2){x / wsum, z / wsum};
}

static double wrap(double a) {
    while (a > POISE_PI)
        a -= 2 * POISE_PI;
    while (a <= -POISE_PI)
        a += 2 * POISE_PI;
    return a;
}

/* The read-back fields as one list of scalars (for smoothing over time). */
#define RB_NFIELDS (POISE_ANGLE_COUNT + 3 + 2 + 2 + 2)

static double *rb_field(rs_readback *rb, int k) {
    if (k < POISE_ANGLE_COUNT) return &rb->dang[k];
    k -= POISE_ANGLE_COUNT;
    if (k < 3) return &rb->pelvis[k];
    k -= 3;
    if (k < 2) return &rb->knee[k];
    k -= 2;
    if (k < 2) return k ? &rb->com_shift.y : &rb->com_shift.x;
    return &rb->swivel[k - 2];
}

/* Smoothing of the read-back over time: a Gaussian of RB_SMOOTH_S seconds. The
 * exaggeration adds (K - 1) x the read-back to the pose, so any frame-to-frame
 * spike the fit left in the source (a pelvis jerk at heel strike) would come out
 * K times larger; smoothed, the added part is the slow stance alone and the
 * source's own spikes stay its own. The mean (and so the mean stance) is kept. */
#define RB_SMOOTH_S 0.1

static int smooth_readback(rs_readback *rb, int n, double frame_time) {
    double sigma = RB_SMOOTH_S / frame_time;
    int half = (int)ceil(3 * sigma);
    if (half < 1 || n < 3) return 0;
    double *x = malloc(sizeof *x * (size_t)n), *k = malloc(sizeof *k * (size_t)(half + 1));
    if (!x || !k) {
        free(x);
        free(k);
        return -1;
    }
    for (int d = 0; d <= half; d++)
        k[d] = exp(-0.5 * d * d / (sigma * sigma));
    for (int field = 0; field < RB_NFIELDS; field++) {
        for (int f = 0; f < n; f++)
            x[f] = *rb_field(&rb[f], field);
        if (field >= RB_NFIELDS - 2) /* swivels are angles: unwrap over time */
            for (int f = 1; f < n; f++)
                x[f] = x[f - 1] + wrap(x[f] - x[f - 1]);
        for (int f = 0; f < n; f++) {
            double sum = 0, wsum = 0;
            for (int g = f - half; g <= f + half; g++) {
                if (g < 0 || g >= n) continue;
                double w = k[abs(g - f)];
                sum += w * x[g], wsum += w;
            }
            *rb_field(&rb[f], field) = sum / wsum;
        }
    }
    free(x);
    free(k);
    return 0;
}

int rs_readback_compute(rs_ctx *c, poise_readback_stats *st) {
    const poise_body *b = c->body;
    const int n = c->n, mean = c->edit->about_mean;
    memset(st, 0, sizeof *st);
    /* Classes over the clip: least total residual. */
    double best_s = INFINITY, best_c = INFINITY;
    int cls_s = POISE_SPINE_LARGE_C, cls_c = POISE_SPINE_LARGE_C;
    for (int cls = POISE_SPINE_LARGE_S; cls < POISE_SPINE_CLASS_COUNT; cls++) {
        double rs = 0, rc = 0, a, bb;
        for (int f = 0; f < n; f++) {
            double x[4], z[4];
            spine_values(&c->base[f], 0, x);
            spine_values(&c->base[f], 2, z);
            rs += fit_sagittal(x, cls, &a, &bb);
            rc += fit_coronal(z, cls, &a);
        }
        if (rs < best_s) best_s = rs, cls_s = cls;
        if (rc < best_c) best_c = rc, cls_c = cls;
    }
    st->sagittal_class = cls_s, st->coronal_class = cls_c;

    /* Per-frame parameters (explained DOFs, lower body, COM offset, swivels). */
    int td[16];
    int ntd = torso_dofs(td);
    double ref_dang[POISE_ANGLE_COUNT] = {0}, ref_x[POISE_ANGLE_COUNT] = {0};
    double ref_lb[5] = {0}, ref_sw[2] = {0};
    poise_vec2 ref_com = {0, 0};
    poise_vec2 *com_off = malloc(sizeof *com_off * (size_t)n);
    poise_vec3(*heading)[2] = malloc(sizeof *heading * (size_t)n);
    double *both = malloc(sizeof *both * (size_t)n);
    double lb_err = 0;
    if (!com_off || !heading || !both) {
        free(com_off);
        free(heading);
        free(both);
        return -1;
    }
    for (int f = 0; f < n; f++) {
        const poise_pose *p = &c->base[f];
        rs_readback *rb = &c->readback[f];
        memset(rb, 0, sizeof *rb);
        double x[4], y[4], z[4], a, bb, ac;
        spine_values(p, 0, x);
        spine_values(p, 1, y);
        spine_values(p, 2, z);
        fit_sagittal(x, cls_s, &a, &bb);
        fit_coronal(z, cls_c, &ac);
        double t = y[0] + y[1] + y[2] + y[3];
        for (int j = 0; j < 4; j++) {
            rb->dang[spine_dof(j, 0)] =
                a * poise_spine_weight(POISE_PLANE_SAGITTAL, (poise_spine_class)cls_s, j) +
                (j == 0 ? bb : 0);
            rb->dang[spine_dof(j, 1)] = t / 4;
            rb->dang[spine_dof(j, 2)] =
                ac * poise_spine_weight(POISE_PLANE_CORONAL, (poise_spine_class)cls_c, j);
        }
        for (int i = 0; i < 4; i++)
            rb->dang[collar_dofs[i]] = p->angle[collar_dofs[i]];

        int root = c->contacts->support[f];
        poise_lb_input in;
        poise_lower_body_read(b, p, root, &c->opt.lower_body, &in);
        rb->pelvis[0] = in.pelvis_x, rb->pelvis[2] = in.pelvis_z;
        const double *cw = &c->contact_w[2 * f];
        /* Knees and the COM offset are exaggerated while both feet are planted
         * (weight ramping with the contacts): in single support the swinging
         * leg's knee is set by where the capture puts its foot, and the COM
         * travels over the support foot as the gait carries it. */
        /* The product, not the smaller of the two: min() has a corner where the
         * two ramps cross, in the middle of the double support. */
        double both_w = both[f] = cw[0] * cw[1];
        rb->knee[0] = in.knee[0] * both_w, rb->knee[1] = in.knee[1] * both_w;
        poise_pose again = *p;
        poise_lower_body_solve(b, &in, &c->opt.lower_body, &again, NULL);
        poise_fk fk0, fk1;
        poise_fk_compute(b, p, &fk0);
        poise_fk_compute(b, &again, &fk1);
        for (int j = 0; j < POISE_JOINT_COUNT; j++)
            lb_err = fmax(lb_err, poise_v3_dist(fk0.joint[j].pos, fk1.joint[j].pos));

        poise_vec3 com = poise_body_com(b, &fk0);
        poise_vec2 centre = support_centre(&fk0, cw, root);
        rs_heading(p, &heading[f][0], &heading[f][1]);
        poise_vec3 off = poise_v3(com.x - centre.x, 0, com.z - centre.y);
        com_off[f] =
            (poise_vec2){poise_v3_dot(off, heading[f][0]), poise_v3_dot(off, heading[f][1])};

        for (int s = 0; s < 2; s++) {
            poise_vec3 w;
            double sw;
            rs_arm_local(b, p, s, &w, &sw);
            /* The swivel of a straight arm is noise: weight it by the elbow bend
             * (full from 20 degrees). */
            double bend = fabs(p->angle[(s ? POISE_DOF_ELBOW_R_X : POISE_DOF_ELBOW_L_X) - 6]);
            double conf = fmin(1, bend / (20 * POISE_DEG));
            rb->swivel[s] = sw * conf * conf;
        }
        if (mean) {
            for (int i = 0; i < ntd; i++)
                ref_dang[td[i]] += rb->dang[td[i]] / n, ref_x[td[i]] += p->angle[td[i]] / n;
            ref_lb[0] += rb->pelvis[0] / n, ref_lb[2] += rb->pelvis[2] / n;
            ref_lb[3] += rb->knee[0] / n, ref_lb[4] += rb->knee[1] / n;
            ref_com.x += com_off[f].x / n, ref_com.y += com_off[f].y / n;
            ref_sw[0] += rb->swivel[0] / n, ref_sw[1] += rb->swivel[1] / n;
        }
    }
    if (!mean) {
        /* Neutral stance: every parameter 0, the COM where the rest pose has it
         * relative to its support centre. */
        poise_pose rest;
        poise_fk fk;
        poise_pose_rest(b, &rest);
        poise_fk_compute(b, &rest, &fk);
        poise_vec3 com = poise_body_com(b, &fk);
        const double both[2] = {1, 1};
        poise_vec2 centre = support_centre(&fk, both, POISE_RIGHT);
        ref_com = (poise_vec2){com.x - centre.x, com.z - centre.y};
    }
    double sum_r2 = 0, sum_d2 = 0, rmax = 0;
    for (int f = 0; f < n; f++) {
        rs_readback *rb = &c->readback[f];
        const poise_pose *p = &c->base[f];
        for (int i = 0; i < ntd; i++) {
            double r = p->angle[td[i]] - rb->dang[td[i]];
            double d = p->angle[td[i]] - ref_x[td[i]];
            sum_r2 += r * r, sum_d2 += d * d;
            rmax = fmax(rmax, fabs(r));
            rb->dang[td[i]] -= ref_dang[td[i]];
        }
        rb->pelvis[0] -= ref_lb[0], rb->pelvis[2] -= ref_lb[2];
        rb->knee[0] -= ref_lb[3], rb->knee[1] -= ref_lb[4];
        for (int s = 0; s < 2; s++)
            rb->swivel[s] = wrap(rb->swivel[s] - ref_sw[s]);
        double du = (com_off[f].x - ref_com.x) * both[f], dv = (com_off[f].y - ref_com.y) * both[f];
        poise_vec3 w =
            poise_v3_add(poise_v3_scale(heading[f][0], du), poise_v3_scale(heading[f][1], dv));
        rb->com_shift = (poise_vec2){w.x, w.z};
    }
    if (smooth_readback(c->readback, n, c->frame_time)) {
        free(com_off);
        free(heading);
        free(both);
        return -1;
    }
    st->residual_rms_deg = sqrt(sum_r2 / ((double)n * ntd)) / POISE_DEG;
    st->residual_max_deg = rmax / POISE_DEG;
    st->explained = sum_d2 > 0 ? 1 - sum_r2 / sum_d2 : 1;
    st->lower_body_error_mm = lb_err * 1000;
    free(com_off);
    free(heading);
    free(both);
    return 0;
}
