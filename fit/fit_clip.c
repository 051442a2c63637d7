/* poise_fit_clip: the canonical body fitted to a recorded clip of any rig, its
 * mapped joints used as 3-D markers (fit/poise/fit.h). Stages: markers from the
 * rig map, proportions from the source, global initialisation of frame 0, a
 * coarse pass over sampled frames, subject calibration of the marker offsets on a
 * spread of them, the tracking pass over every frame (chunks across threads),
 * and the error metrics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_util.h"
#include "poise/fit.h"
#include "poise/fit_ceres.h"

void poise_fit_clip_options_default(poise_fit_clip_options *o) {
    o->threads = 2;
    o->calibration_frames = 24;
    o->fit_offsets = 1;
    o->offset_prior = 0.05;
    o->max_iterations = 10;
    o->function_tolerance = 1e-6;
    o->predict = 1;
    o->calibration_gauss_newton = 0;
}

void poise_fit_clip_result_free(poise_fit_clip_result *r) {
    free(r->poses);
    r->poses = NULL;
    r->nframes = 0;
}

/* ---- canonical identity map ---- */

int poise_fit_rigmap_canonical(const poise_clip *clip, poise_rigmap *map) {
    poise_rigmap_clear(map);
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        int s = poise_clip_find_joint(clip, poise_joint_name(j));
        if (s < 0 || clip->joints[s].is_end_site) {
            poise_rigmap_clear(map);
            return 0;
        }
        map->source[j] = s;
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        int parent = map->source[poise_end_site_parent(e)];
        for (int s = 0; s < clip->njoints; s++)
            if (clip->joints[s].parent == parent && clip->joints[s].is_end_site) {
                map->source[POISE_RIGMAP_END(e)] = s;
                break;
            }
    }
    poise_error err;
    if (poise_rigmap_check(clip, map, &err)) {
        poise_rigmap_clear(map);
        return 0;
    }
    map->method = "canonical";
    return 1;
}

/* ---- markers ---- */

/* The joint carrying target t's marker and its nominal position there: a joint's
 * marker rides on the parent segment at the joint's rest offset (the pelvis on
 * itself at 0), an end site's on its parent joint at the end offset. */
static poise_ceres_marker target_marker(const poise_body *b, int t) {
    poise_ceres_marker m;
    if (t < POISE_JOINT_COUNT) {
        m.joint = t == POISE_PELVIS ? POISE_PELVIS : poise_joint_parent(t);
        m.local = t == POISE_PELVIS ? poise_v3(0, 0, 0) : b->offset[t];
    } else {
        int e = t - POISE_JOINT_COUNT;
        m.joint = poise_end_site_parent(e);
        m.local = b->end_offset[e];
    }
    return m;
}

/* Bones measured from the source: (bone, child target, parent target). */
static const int bone_ends[][3] = {
    {POISE_BONE_LUMBAR, POISE_ABDOMEN, POISE_PELVIS},
    {POISE_BONE_SPINE, POISE_CHEST, POISE_ABDOMEN},
    {POISE_BONE_THORAX, POISE_NECK, POISE_CHEST},
    {POISE_BONE_NECK, POISE_HEAD, POISE_NECK},
    {POISE_BONE_HEAD, POISE_RIGMAP_END(POISE_END_HEAD), POISE_HEAD},
    {POISE_BONE_CLAVICLE_L, POISE_SHOULDER_L, POISE_COLLAR_L},
    {POISE_BONE_UPPER_ARM_L, POISE_ELBOW_L, POISE_SHOULDER_L},
    {POISE_BONE_FOREARM_L, POISE_WRIST_L, POISE_ELBOW_L},
    {POISE_BONE_HAND_L, POISE_RIGMAP_END(POISE_END_HAND_L), POISE_WRIST_L},
    {POISE_BONE_CLAVICLE_R, POISE_SHOULDER_R, POISE_COLLAR_R},
    {POISE_BONE_UPPER_ARM_R, POISE_ELBOW_R, POISE_SHOULDER_R},
    {POISE_BONE_FOREARM_R, POISE_WRIST_R, POISE_ELBOW_R},
    {POISE_BONE_HAND_R, POISE_RIGMAP_END(POISE_END_HAND_R), POISE_WRIST_R},
    {POISE_BONE_PELVIS_L, POISE_HIP_L, POISE_PELVIS},
    {POISE_BONE_THIGH_L, POISE_KNEE_L, POISE_HIP_L},
    {POISE_BONE_SHANK_L, POISE_ANKLE_L, POISE_KNEE_L},
    {POISE_BONE_FOOT_L, POISE_RIGMAP_END(POISE_END_TOE_L), POISE_ANKLE_L},
    {POISE_BONE_PELVIS_R, POISE_HIP_R, POISE_PELVIS},
    {POISE_BONE_THIGH_R, POISE_KNEE_R, POISE_HIP_R},
    {POISE_BONE_SHANK_R, POISE_ANKLE_R, POISE_KNEE_R},
    {POISE_BONE_FOOT_R, POISE_RIGMAP_END(POISE_END_TOE_R), POISE_ANKLE_R},
};

/* Working state of one fit. Positions of the mapped source joints per frame,
 * compacted to the mapped targets: pos[f * n + i] is marker i (target tgt[i]). */
typedef struct clip_fit {
    const poise_clip *clip;
    const poise_fit_clip_options *opt;
    poise_body body;
    int n;                                    /* markers */
    int tgt[POISE_RIGMAP_TARGET_COUNT];       /* marker -> target */
    int marker_of[POISE_RIGMAP_TARGET_COUNT]; /* target -> marker or -1 */
    poise_ceres_marker m[POISE_RIGMAP_TARGET_COUNT];
    poise_vec3 off[POISE_RIGMAP_TARGET_COUNT];
    poise_vec3 *pos;
    int nframes;
    poise_pose *poses;
    int *iters;
    /* Coarse pass: frames sample[k] with poses coarse[k]. */
    int nsamples, *sample;
    poise_pose *coarse;
    long coarse_iterations;
    /* Tracking: per-angle damping (weak_dof) and which angles it holds harder. */
    double angle_damping[POISE_ANGLE_COUNT];
    signed char weak[POISE_ANGLE_COUNT];
    /* Tracking chunks. */
    int nchunks;
    poise_error chunk_err[64];
} clip_fit;

static int load_positions(clip_fit *F, const poise_rigmap *map, poise_error *err) {
    const poise_clip *c = F->clip;
    poise_xform *w = malloc(sizeof *w * (size_t)c->njoints);
    F->pos = malloc(sizeof *F->pos * (size_t)F->nframes * (size_t)F->n);
    if (!w || !F->pos) {
        free(w);
        return poise_error_set(err, "fit: out of memory for %d frames", F->nframes);
    }
    for (int f = 0; f < F->nframes; f++) {
        poise_clip_world(c, f, w);
        for (int i = 0; i < F->n; i++) {
            poise_vec3 p = w[map->source[F->tgt[i]]].pos;
            if (!isfinite(p.x) || !isfinite(p.y) || !isfinite(p.z)) {
                free(w);
                return poise_error_set(err, "fit: frame %d: joint '%s' has a non-finite position",
                                       f, c->joints[map->source[F->tgt[i]]].name);
            }
            F->pos[(size_t)f * F->n + i] = p;
        }
    }
    free(w);
    return 0;
}

/* Proportions from the source. */
static int set_proportions(clip_fit *F, const poise_rigmap *map, int canonical, poise_error *err) {
    const poise_clip *c = F->clip;
    poise_rigmap_height h;
    poise_error herr;
    double height = 1.7;
    if (!poise_rigmap_height_m(c, map, &h, &herr) && isfinite(h.height_m) && h.height_m > 0.5 &&
        h.height_m < 2.8)
        height = h.height_m;
    if (poise_body_init(&F->body, height, err)) return -1;
    if (canonical) {
        /* The clip's own offsets: exact proportions. */
        double s = poise_unit_scale_m(c->unit);
        for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
            int j = map->source[t];
            if (j < 0) continue;
            poise_vec3 o = poise_v3_scale(
                poise_v3(c->joints[j].offset[0], c->joints[j].offset[1], c->joints[j].offset[2]),
                s);
            if (t < POISE_JOINT_COUNT)
                F->body.offset[t] = o;
            else
                F->body.end_offset[t - POISE_JOINT_COUNT] = o;
        }
        poise_body_update_mass(&F->body);
        return 0;
    }
    double *d = malloc(sizeof *d * (size_t)F->nframes);
    if (!d) return poise_error_set(err, "fit: out of memory");
    /* Every bone with both ends mapped, plus chest -> collar (not a poise_bone:
     * its offset is scaled in place). A length the source has as ~0 (CMU's
     * Spine1, Neck and LeftShoulder share one point) stays ~0 (1 mm): a default
     * length there would misplace everything further down the chain. */
    const int nb = (int)(sizeof bone_ends / sizeof bone_ends[0]);
    for (int b = 0; b < nb + 2; b++) {
        int child = b < nb ? bone_ends[b][1] : b == nb ? POISE_COLLAR_L : POISE_COLLAR_R;
        int parent = b < nb ? bone_ends[b][2] : POISE_CHEST;
        int ci = F->marker_of[child], pi = F->marker_of[parent];
        if (ci < 0 || pi < 0) continue;
        for (int f = 0; f < F->nframes; f++)
            d[f] = poise_v3_dist(F->pos[(size_t)f * F->n + ci], F->pos[(size_t)f * F->n + pi]);
        double len = fit_median(d, (size_t)F->nframes);
        if (!(len < 1.5)) continue;
        if (len < 0.001) len = 0.001;
        if (b < nb) {
            poise_body_set_length(&F->body, bone_ends[b][0], len, NULL);
        } else {
            poise_vec3 *o = &F->body.offset[child];
            *o = poise_v3_scale(*o, len / poise_v3_norm(*o));
        }
    }
    poise_body_update_mass(&F->body);
    free(d);
    return 0;
}

/* Orthonormal frame (columns x = left, y = up, z = x cross y) from two vectors. */
static poise_mat3 frame_from(poise_vec3 left, poise_vec3 up) {
    poise_vec3 x = poise_v3_normalize(left);
    poise_vec3 y = poise_v3_normalize(poise_v3_madd(up, x, -poise_v3_dot(up, x)));
    poise_vec3 z = poise_v3_cross(x, y);
    poise_mat3 R = {{x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z}};
    return R;
}

/* Root of frame 0 from the pelvis-carried markers (pelvis, hips, abdomen) and the
 * first mapped spine/head marker above them. */
static int init_root(clip_fit *F, int frame, poise_pose *pose, poise_error *err) {
    poise_pose_rest(&F->body, pose);
    poise_fk rest;
    poise_fk_compute(&F->body, pose, &rest);
    const poise_vec3 *P = F->pos + (size_t)frame * F->n;
    int ip = F->marker_of[POISE_PELVIS], il = F->marker_of[POISE_HIP_L],
        ir = F->marker_of[POISE_HIP_R];
    int iu = -1, up_joint = -1;
    static const int ups[] = {POISE_NECK, POISE_CHEST, POISE_HEAD, POISE_ABDOMEN};
    for (size_t k = 0; k < sizeof ups / sizeof ups[0] && iu < 0; k++)
        if (F->marker_of[ups[k]] >= 0) iu = F->marker_of[ups[k]], up_joint = ups[k];
    if (iu < 0)
        return poise_error_set(err, "fit: the rig map has no spine, neck or head joint: nothing "
                                    "shows which way is up");
    poise_vec3 mid = poise_v3_lerp(P[il], P[ir], 0.5);
    poise_mat3 Fo = frame_from(poise_v3_sub(P[il], P[ir]), poise_v3_sub(P[iu], mid));
    poise_vec3 rmid = poise_v3_lerp(rest.joint[POISE_HIP_L].pos, rest.joint[POISE_HIP_R].pos, 0.5);
    poise_mat3 Fm =
        frame_from(poise_v3_sub(rest.joint[POISE_HIP_L].pos, rest.joint[POISE_HIP_R].pos),
                   poise_v3_sub(rest.joint[up_joint].pos, rmid));
    poise_quat q = poise_mat3_to_quat(poise_mat3_mul(Fo, poise_mat3_transpose(Fm)));
    poise_xform T;
    T.rot = q;
    T.pos = P[ip];
    /* Refine with the points the pelvis frame carries. */
    poise_vec3 src[4], dst[4];
    int k = 0;
    static const int carried[] = {POISE_PELVIS, POISE_HIP_L, POISE_HIP_R, POISE_ABDOMEN};
    for (int c = 0; c < 4; c++) {
        int i = F->marker_of[carried[c]];
        if (i < 0) continue;
        src[k] = F->m[i].local, dst[k] = P[i], k++;
    }
    if (k >= 3) {
        poise_xform R = T;
        if (!poise_ceres_rigid_align(src, dst, NULL, k, &R, NULL, NULL)) T = R;
    }
    pose->root_rot = T.rot;
    pose->root_pos = T.pos;
    return 0;
}

/* Swing initialisation of every joint after the root: parents first, each joint
 * turned (shortest rotation, projected onto its DOFs) so that the marker of its
 * child points where the source's does. Gives LM a start in the right basin for
 * poses far from rest (a crouch, arms overhead) where starting at rest falls
 * into a local minimum. */
static const int swing_child[POISE_JOINT_COUNT] = {
    [POISE_ABDOMEN] = POISE_CHEST,
    [POISE_CHEST] = POISE_NECK,
    [POISE_NECK] = POISE_HEAD,
    [POISE_HEAD] = POISE_RIGMAP_END(POISE_END_HEAD),
    [POISE_COLLAR_L] = POISE_SHOULDER_L,
    [POISE_SHOULDER_L] = POISE_ELBOW_L,
    [POISE_ELBOW_L] = POISE_WRIST_L,
    [POISE_WRIST_L] = POISE_RIGMAP_END(POISE_END_HAND_L),
    [POISE_COLLAR_R] = POISE_SHOULDER_R,
    [POISE_SHOULDER_R] = POISE_ELBOW_R,
    [POISE_ELBOW_R] = POISE_WRIST_R,
    [POISE_WRIST_R] = POISE_RIGMAP_END(POISE_END_HAND_R),
    [POISE_HIP_L] = POISE_KNEE_L,
    [POISE_KNEE_L] = POISE_ANKLE_L,
    [POISE_ANKLE_L] = POISE_RIGMAP_END(POISE_END_TOE_L),
    [POISE_HIP_R] = POISE_KNEE_R,
    [POISE_KNEE_R] = POISE_ANKLE_R,
    [POISE_ANKLE_R] = POISE_RIGMAP_END(POISE_END_TOE_R),
};

static void swing_init(const clip_fit *F, const poise_vec3 *y, poise_pose *pose) {
    for (int j = 1; j < POISE_JOINT_COUNT; j++) {
        int c = swing_child[j], i = F->marker_of[c];
        if (i < 0) continue;
        poise_fk fk;
        poise_fk_compute(&F->body, pose, &fk);
        const poise_xform *X = &fk.joint[j];
        poise_vec3 u = poise_v3_sub(poise_xform_apply(*X, F->m[i].local), X->pos);
        poise_vec3 v = poise_v3_sub(y[i], X->pos);
        if (poise_v3_norm(u) < 0.02 || poise_v3_norm(v) < 0.02) continue;
        poise_quat q = poise_quat_from_to(poise_v3_normalize(u), poise_v3_normalize(v));
        poise_quat world = poise_quat_mul(q, X->rot);
        poise_quat parent = fk.joint[poise_joint_parent(j)].rot;
        poise_pose_set_joint_rotation(pose, j, poise_quat_mul(poise_quat_conj(parent), world));
        for (int d = poise_joint_first_dof(j);
             d < poise_joint_first_dof(j) + poise_joint_dof_count(j); d++) {
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            double *a = &pose->angle[d - 6];
            *a = *a < lo ? lo : *a > hi ? hi : *a;
        }
    }
}

/* Relative cost change at which a coarse-pass frame stops (after frame 0). */
#define COARSE_TOLERANCE 1e-3

static void solver_options(const clip_fit *F, int iterations, poise_ceres_options *o) {
    poise_ceres_options_default(o);
    o->max_iterations = iterations;
    o->function_tolerance = F->opt->function_tolerance;
    o->parameter_tolerance = 1e-7;
}

/* Angles the clip's markers barely observe, held to the previous frame harder
 * than the rest: ankle inversion/eversion (Z). The foot carries two markers,
 * ankle and toe, and the toe lies nearly on the Z axis, so only the calibrated
 * offsets and noise steer the angle: with the default 1e-3 damping it swung
 * between its +-35 deg limits within 1-4 frames (CMU 131_01), which the
 * restyle reported as pops. WEAK_DAMPING is metres of marker residual per
 * radian (0.1 rad costs as much as a 5 mm marker error): on 131_01 frames
 * 0-299 the largest ankle Z step drops from 70 to 8 deg, the restyle's pops
 * from 4 to 0, and the median mapped-joint error goes 1.98 -> 1.92 mm. (The
 * wrist, neck and head twists wander too, but holding them changes the
 * restyle's reach tests; left for now.) */
#define WEAK_DAMPING 0.05
static const char *const weak_dofs[] = {"ankle_l.z", "ankle_r.z"};

static void set_damping(clip_fit *F) {
    poise_ceres_options d;
    poise_ceres_options_default(&d);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        F->weak[i] = 0;
        for (size_t k = 0; k < sizeof weak_dofs / sizeof weak_dofs[0]; k++)
            if (!strcmp(poise_dof_name(6 + i), weak_dofs[k])) F->weak[i] = 1;
        F->angle_damping[i] = F->weak[i] ? WEAK_DAMPING : d.damping;
    }
}

/* Constant-velocity prediction of the next pose from the last two (angles and
 * root position extrapolated, root rotation by the last relative rotation).
 * Weak angles are not extrapolated: their hold is to the previous frame. */
static poise_pose predict(const clip_fit *F, const poise_pose *prev2, const poise_pose *prev) {
    poise_pose p = *prev;
    p.root_pos = poise_v3_sub(poise_v3_scale(prev->root_pos, 2.0), prev2->root_pos);
    poise_quat d = poise_quat_mul(prev->root_rot, poise_quat_conj(prev2->root_rot));
    p.root_rot = poise_quat_normalize(poise_quat_mul(d, prev->root_rot));
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        if (!F->weak[i]) p.angle[i] = 2.0 * prev->angle[i] - prev2->angle[i];
    return p;
}

/* A coarse-pass frame whose solve leaves an RMS marker error above this
 * (metres; a good fit without offsets is at 5-20 mm) is solved again from the
 * global initialisation of frame 0 (root from the hips and spine, swing of
 * every joint), and the better of the two kept: a start from a far-apart or
 * very different previous sample can end in a wrong basin (bvhio's 2-frame
 * example: 8-29 mm median error depending on rounding, 7.7 with the retry). */
#define COARSE_RETRY_RMS 0.03
/* Samples of the coarse pass, at most (evenly spaced; 4 frames apart or
 * closer are warm starts). They seed the calibration (24 of them) and the
 * chunks; 240 instead cost 5-10% more CPU for the same errors on the 22 clips
 * of tests/unit/test_fit_clip.c. */
#define COARSE_MAX_SAMPLES 100
/* A tracking frame whose RMS marker error (offsets fitted: good frames are at
 * 1-10 mm) stays above this is solved again from the coarse pose at or before
 * it, and the better kept. */
#define TRACK_RETRY_RMS 0.02

static double rms_of(const clip_fit *F, double cost) {
    return sqrt(2.0 * cost / (3.0 * F->n));
}

/* Coarse pass over sampled frames, markers without offsets. */
static int coarse_pass(clip_fit *F, poise_error *err) {
    int stride = (F->nframes + COARSE_MAX_SAMPLES - 1) / COARSE_MAX_SAMPLES;
    if (stride < 1) stride = 1;
    F->nsamples = (F->nframes - 1) / stride + 1;
    F->sample = malloc(sizeof *F->sample * (size_t)F->nsamples);
    F->coarse = malloc(sizeof *F->coarse * (size_t)F->nsamples);
    if (!F->sample || !F->coarse) return poise_error_set(err, "fit: out of memory");
    poise_pose pose;
    if (init_root(F, 0, &pose, err)) return -1;
    swing_init(F, F->pos, &pose);
    poise_ceres_options o;
    signed char held[POISE_DOF_COUNT] = {0};
    poise_ceres_marker_solver *S;
    if (poise_ceres_marker_solver_new(&F->body, F->m, F->n, &S, err)) return -1;
    int rc = 0;
    for (int k = 0; k < F->nsamples && !rc; k++) {
        int f = k * stride;
        const poise_vec3 *y = F->pos + (size_t)f * F->n;
        F->sample[k] = f;
        solver_options(F, k == 0 ? 200 : 50, &o);
        o.cold_start = k == 0 || stride > 4; /* far apart samples are not warm starts */
        /* Coarse poses only seed the calibration and the chunks, which solve
         * them again: a loose tolerance halves the pass. */
        if (k > 0) o.function_tolerance = COARSE_TOLERANCE;
        poise_ceres_summary sum = {0};
        rc = poise_ceres_marker_solver_solve(S, F->off, y, NULL, &o, &pose, held, &sum, err);
        F->coarse_iterations += sum.iterations;
        if (!rc && k > 0 && rms_of(F, sum.final_cost) > COARSE_RETRY_RMS) {
            poise_pose retry;
            signed char held2[POISE_DOF_COUNT] = {0};
            poise_ceres_summary sum2 = {0};
            rc = init_root(F, f, &retry, err);
            if (!rc) {
                swing_init(F, y, &retry);
                solver_options(F, 200, &o);
                o.cold_start = 1;
                rc = poise_ceres_marker_solver_solve(S, F->off, y, NULL, &o, &retry, held2, &sum2,
                                                     err);
                F->coarse_iterations += sum2.iterations;
            }
            if (!rc && sum2.final_cost < sum.final_cost) {
                pose = retry;
                memcpy(held, held2, sizeof held);
            }
        }
        if (rc) poise_error_prefix(err, "frame %d", f);
        F->coarse[k] = pose;
    }
    poise_ceres_marker_solver_free(S);
    return rc;
}

/* Subject calibration on k frames spread over the coarse pass, rounds of
 * (a) every frame's pose solved with the current offsets (Ceres, in parallel,
 *     each round warm-started from the last);
 * (b) an offset step given those poses: by default every marker offset in
 *     closed form with the poses held (closed_form_offsets); with
 *     opt->calibration_gauss_newton the Gauss-Newton step of the joint problem
 *     with the poses eliminated (poise_ceres_marker_offset_step), which lets
 *     the poses follow the offsets.
 * The cost of a round is the sum of its pose solves' costs plus the prior. A
 * round worse than the last accepted one (a Gauss-Newton step that overshot
 * along a direction the data barely see) is undone (offsets, poses, active
 * sets) and replaced by the closed form, which cannot increase it; the
 * Gauss-Newton step is damped (Levenberg-Marquardt) from then on, less after
 * each success. Stops when a round gains less than CALIB_TOLERANCE of the
 * cost, or after CALIB_MAX_ROUNDS (with the best state). The closed form alone
 * creeps along the pose/offset valley (still 0.2 mm per round after 12 rounds
 * on Bandai), but what it still gains there is below the noise of the
 * tracking: 8 rounds (stopping early at < 1% gain per round) give the same
 * median errors on the 22 clips of tests/unit/test_fit_clip.c as 12. Fewer than
 * CALIB_MIN_SCHUR_FRAMES frames leave the joint problem underdetermined (the
 * offsets would absorb the poses' errors): closed form only. */
#define CALIB_MAX_ROUNDS 8
#define CALIB_TOLERANCE 1e-2
#define CALIB_DAMPING 1e-3 /* the pose solves' default angle damping */
#define CALIB_MIN_SCHUR_FRAMES 8
typedef struct calib_ctx {
    clip_fit *F;
    int k;
    int *frame;
    poise_pose *poses;
    int *iters;
    signed char *held;                  /* k x 48 limit active sets */
    poise_ceres_marker_solver **solver; /* one per frame, reused over rounds */
    poise_vec3 *targets;                /* k x n */
    double *cost;                       /* k: each pose solve's final cost */
    int round;
    poise_error err[64];
} calib_ctx;

static int calib_solve_frame(void *vctx, int i) {
    calib_ctx *C = vctx;
    clip_fit *F = C->F;
    poise_ceres_options o;
    /* Later rounds start from the last round's pose, a warm start like a
     * tracking frame's, with its iteration cap. */
    solver_options(F, C->round == 0 ? 50 : F->opt->max_iterations, &o);
    o.cold_start = C->round == 0;
    poise_ceres_summary sum = {0};
    poise_error *err = &C->err[i % 64];
    if (!C->solver[i] && poise_ceres_marker_solver_new(&F->body, F->m, F->n, &C->solver[i], err))
        return -1;
    int rc = poise_ceres_marker_solver_solve(
        C->solver[i], F->off, F->pos + (size_t)C->frame[i] * F->n, NULL, &o, &C->poses[i],
        C->held + (size_t)i * POISE_DOF_COUNT, &sum, err);
    C->iters[i] += sum.iterations;
    C->cost[i] = sum.final_cost;
    return rc;
}

/* Offsets in closed form given the poses (poses held): minimising
 * sum_f |X_f (local + off) - y_f|^2 + prior^2 |off|^2 gives
 * off = sum_f (R_f^T (y_f - o_f) - local) / (k + prior^2). */
static void closed_form_offsets(clip_fit *F, const calib_ctx *C, double lambda2) {
    for (int m = 0; m < F->n; m++) {
        poise_vec3 acc = poise_v3(0, 0, 0);
        for (int i = 0; i < C->k; i++) {
            poise_fk fk;
            poise_fk_compute(&F->body, &C->poses[i], &fk);
            const poise_xform *X = &fk.joint[F->m[m].joint];
            poise_vec3 y = C->targets[(size_t)i * F->n + m];
            poise_vec3 local = poise_quat_rotate(poise_quat_conj(X->rot), poise_v3_sub(y, X->pos));
            acc = poise_v3_add(acc, poise_v3_sub(local, F->m[m].local));
        }
        F->off[m] = poise_v3_scale(acc, 1.0 / (C->k + lambda2));
    }
}

static int calibrate(clip_fit *F, poise_fit_clip_result *res, poise_error *err) {
    int k = F->opt->calibration_frames;
    if (k > F->nsamples) k = F->nsamples;
    if (k < 1) k = 1;
    calib_ctx C;
    memset(&C, 0, sizeof C);
    C.F = F, C.k = k;
    C.frame = malloc(sizeof *C.frame * (size_t)k);
    C.poses = malloc(sizeof *C.poses * (size_t)k);
    C.iters = calloc((size_t)k, sizeof *C.iters);
    C.held = calloc((size_t)k * POISE_DOF_COUNT, 1);
    C.solver = calloc((size_t)k, sizeof *C.solver);
    C.targets = malloc(sizeof *C.targets * (size_t)k * (size_t)F->n);
    C.cost = calloc((size_t)k, sizeof *C.cost);
    if (!C.frame || !C.poses || !C.iters || !C.held || !C.solver || !C.targets || !C.cost) {
        free(C.frame), free(C.poses), free(C.iters), free(C.held), free(C.solver), free(C.targets);
        free(C.cost);
        return poise_error_set(err, "fit: out of memory");
    }
    int *sample_of = malloc(sizeof *sample_of * (size_t)k);
    if (!sample_of) {
        free(C.frame), free(C.poses), free(C.iters), free(C.held), free(C.solver), free(C.targets);
        free(C.cost);
        return poise_error_set(err, "fit: out of memory");
    }
    for (int i = 0; i < k; i++) {
        int s = k == 1 ? 0 : (int)((double)i * (F->nsamples - 1) / (k - 1) + 0.5);
        sample_of[i] = s;
        C.frame[i] = F->sample[s];
        C.poses[i] = F->coarse[s];
        memcpy(C.targets + (size_t)i * F->n, F->pos + (size_t)C.frame[i] * F->n,
               sizeof *C.targets * (size_t)F->n);
    }
    double lambda2 = F->opt->offset_prior * F->opt->offset_prior;
    int rounds = 0, rc = 0;
    double best = INFINITY;
    /* The last accepted state: offsets, and the poses and active sets solved
     * for them. */
    poise_vec3 base[POISE_RIGMAP_TARGET_COUNT];
    poise_pose *base_poses = malloc(sizeof *base_poses * (size_t)k);
    signed char *base_held = malloc((size_t)k * POISE_DOF_COUNT);
    if (!base_poses || !base_held) rc = poise_error_set(err, "fit: out of memory");
    memcpy(base, F->off, sizeof base);
    int use_schur = F->opt->calibration_gauss_newton && k >= CALIB_MIN_SCHUR_FRAMES;
    double lm = 0;
    const int maxr = CALIB_MAX_ROUNDS;
    const double tol = CALIB_TOLERANCE;
    while (!rc && rounds < maxr) {
        C.round = rounds++;
        if (fit_parallel_for(k, F->opt->threads, calib_solve_frame, &C)) {
            for (int i = 0; i < 64; i++)
                if (C.err[i].message[0]) {
                    *err = C.err[i];
                    break;
                }
            rc = -1;
            break;
        }
        double total = 0;
        for (int i = 0; i < k; i++)
            total += C.cost[i];
        for (int m = 0; m < F->n; m++)
            total += 0.5 * lambda2 * poise_v3_dot(F->off[m], F->off[m]);
        int schur = use_schur;
        if (total > best) {
            /* The Gauss-Newton step overshot (along a direction the data barely
             * see): back to the last accepted state, and this round the
             * offsets-only closed form, which cannot increase the cost. */
            memcpy(F->off, base, sizeof base);
            memcpy(C.poses, base_poses, sizeof *base_poses * (size_t)k);
            memcpy(C.held, base_held, (size_t)k * POISE_DOF_COUNT);
            schur = 0;
            lm = lm > 0 ? 10 * lm : 0.1;
        } else {
            int converged = best - total < tol * total;
            best = total;
            memcpy(base, F->off, sizeof base);
            memcpy(base_poses, C.poses, sizeof *base_poses * (size_t)k);
            memcpy(base_held, C.held, (size_t)k * POISE_DOF_COUNT);
            lm *= 0.3;
            if (converged || rounds >= maxr) break;
        }
        if (!schur)
            closed_form_offsets(F, &C, lambda2);
        else if (poise_ceres_marker_offset_step(&F->body, F->m, F->n, k, C.poses, C.targets, C.held,
                                                CALIB_DAMPING, F->opt->offset_prior, lm, F->off,
                                                NULL, err))
            rc = -1;
    }
    if (!rc && rounds >= maxr) {
        memcpy(F->off, base, sizeof base);
    }
    /* The calibrated poses are better starts than the coarse ones (solved with
     * the final offsets' predecessors rather than none): the tracking chunks
     * start from them where they coincide (bvhio's 2-frame example: 41 -> 8 mm
     * median error). */
    if (!rc)
        for (int i = 0; i < k; i++)
            F->coarse[sample_of[i]] = base_poses[i];
    free(base_poses), free(base_held), free(sample_of);
    long it = 0;
    for (int i = 0; i < k; i++)
        it += C.iters[i];
    for (int i = 0; i < k; i++)
        poise_ceres_marker_solver_free(C.solver[i]);
    free(C.frame), free(C.poses), free(C.iters), free(C.held), free(C.solver), free(C.targets);
    free(C.cost);
    if (rc) return -1;
    res->calibration_frames = k;
    res->calibration_rounds = rounds;
    res->calibration_iterations = (int)it;
    return 0;
}

/* Tracking: chunk c of nchunks, warm-started from the coarse pose at or before
 * its first frame. */
static int track_chunk(void *ctx, int c) {
    clip_fit *F = ctx;
    int a = (int)((long)F->nframes * c / F->nchunks),
        b = (int)((long)F->nframes * (c + 1) / F->nchunks);
    int k = 0;
    while (k + 1 < F->nsamples && F->sample[k + 1] <= a)
        k++;
    poise_pose pose = F->coarse[k];
    poise_ceres_options o;
    signed char held[POISE_DOF_COUNT] = {0};
    poise_ceres_marker_solver *S;
    if (poise_ceres_marker_solver_new(&F->body, F->m, F->n, &S, &F->chunk_err[c])) return -1;
    int rc = 0;
    for (int f = a; f < b && !rc; f++) {
        solver_options(F, f == a ? 100 : F->opt->max_iterations, &o);
        o.cold_start = f == a;
        if (f > a) o.angle_damping = F->angle_damping;
        if (f >= a + 2 && F->opt->predict) pose = predict(F, &F->poses[f - 2], &F->poses[f - 1]);
        poise_ceres_summary sum = {0};
        rc = poise_ceres_marker_solver_solve(S, F->off, F->pos + (size_t)f * F->n, NULL, &o, &pose,
                                             held, &sum, &F->chunk_err[c]);
        while (k + 1 < F->nsamples && F->sample[k + 1] <= f)
            k++;
        if (!rc && f > a && rms_of(F, sum.final_cost) > TRACK_RETRY_RMS) {
            /* Lost (a wrong basin the previous frames led into): solve again
             * from the coarse pose at or before this frame, keep the better. */
            poise_pose retry = F->coarse[k];
            signed char held2[POISE_DOF_COUNT] = {0};
            poise_ceres_summary sum2 = {0};
            solver_options(F, 100, &o);
            o.cold_start = 1;
            rc = poise_ceres_marker_solver_solve(S, F->off, F->pos + (size_t)f * F->n, NULL, &o,
                                                 &retry, held2, &sum2, &F->chunk_err[c]);
            sum.iterations += sum2.iterations;
            if (!rc && sum2.final_cost < sum.final_cost) {
                pose = retry;
                memcpy(held, held2, sizeof held);
            }
        }
        if (rc) poise_error_prefix(&F->chunk_err[c], "frame %d", f);
        F->poses[f] = pose;
        F->iters[f] = sum.iterations;
    }
    poise_ceres_marker_solver_free(S);
    return rc;
}

static int measure(clip_fit *F, poise_fit_clip_result *res, poise_error *err) {
    size_t total = (size_t)F->nframes * F->n;
    double *e = malloc(sizeof *e * total), *ec = malloc(sizeof *ec * total);
    double *per = malloc(sizeof *per * (size_t)F->nframes);
    if (!e || !ec || !per) {
        free(e), free(ec), free(per);
        return poise_error_set(err, "fit: out of memory");
    }
    double sum = 0, mx = 0;
    for (int f = 0; f < F->nframes; f++) {
        poise_fk fk;
        poise_fk_compute(&F->body, &F->poses[f], &fk);
        for (int i = 0; i < F->n; i++) {
            const poise_xform *X = &fk.joint[F->m[i].joint];
            poise_vec3 src = F->pos[(size_t)f * F->n + i];
            double d =
                poise_v3_dist(poise_xform_apply(*X, poise_v3_add(F->m[i].local, F->off[i])), src);
            double dc = poise_v3_dist(poise_xform_apply(*X, F->m[i].local), src);
            e[(size_t)f * F->n + i] = 1e3 * d;
            ec[(size_t)f * F->n + i] = 1e3 * dc;
            sum += 1e3 * d;
            if (1e3 * d > mx) mx = 1e3 * d;
        }
    }
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        res->target_median_mm[t] = res->target_max_mm[t] = NAN;
    for (int i = 0; i < F->n; i++) {
        double m = 0;
        for (int f = 0; f < F->nframes; f++) {
            per[f] = e[(size_t)f * F->n + i];
            if (per[f] > m) m = per[f];
        }
        res->target_median_mm[F->tgt[i]] = fit_median(per, (size_t)F->nframes);
        res->target_max_mm[F->tgt[i]] = m;
    }
    res->error_mean_mm = sum / (double)total;
    res->error_max_mm = mx;
    res->error_median_mm = fit_median(e, total);
    res->centre_error_median_mm = fit_median(ec, total);
    free(e), free(ec), free(per);
    return 0;
}

int poise_fit_clip(const poise_clip *clip, const poise_rigmap *map,
                   const poise_fit_clip_options *opt_in, poise_fit_clip_result *res,
                   poise_error *err) {
    double t0 = fit_now_s();
    memset(res, 0, sizeof *res);
    poise_fit_clip_options opt;
    if (opt_in)
        opt = *opt_in;
    else
        poise_fit_clip_options_default(&opt);
    if (clip->nframes < 1) return poise_error_set(err, "fit: the clip has no frames");
    if (poise_rigmap_check(clip, map, err)) return -1;
    clip_fit F;
    memset(&F, 0, sizeof F);
    F.clip = clip, F.opt = &opt, F.nframes = clip->nframes;
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        F.marker_of[t] = -1;
        if (map->source[t] < 0) continue;
        F.marker_of[t] = F.n;
        F.tgt[F.n++] = t;
        res->mapped[t] = 1;
    }
    if (F.n < 6 || F.marker_of[POISE_PELVIS] < 0 || F.marker_of[POISE_HIP_L] < 0 ||
        F.marker_of[POISE_HIP_R] < 0)
        return poise_error_set(err,
                               "fit: nothing to fit: the rig map (%s) maps %d canonical joints and "
                               "end sites; at least 6, among them pelvis, hip_l and hip_r, are "
                               "needed (poise info shows the map; --map overrides it)",
                               map->method, F.n);
    res->nmarkers = F.n;
    int rc = -1;
    if (load_positions(&F, map, err)) goto done;
    if (set_proportions(&F, map, !strcmp(map->method, "canonical"), err)) goto done;
    for (int i = 0; i < F.n; i++)
        F.m[i] = target_marker(&F.body, F.tgt[i]);
    double t_coarse = fit_now_s();
    if (coarse_pass(&F, err)) goto done;
    double tc = fit_now_s();
    res->coarse_time_s = tc - t_coarse;
    if (opt.fit_offsets && calibrate(&F, res, err)) goto done;
    res->calibration_time_s = fit_now_s() - tc;
    F.poses = malloc(sizeof *F.poses * (size_t)F.nframes);
    F.iters = calloc((size_t)F.nframes, sizeof *F.iters);
    if (!F.poses || !F.iters) {
        poise_error_set(err, "fit: out of memory for %d frames", F.nframes);
        goto done;
    }
    set_damping(&F);
    F.nchunks = opt.threads < 1 ? 1 : opt.threads > 64 ? 64 : opt.threads;
    if (F.nchunks > F.nframes) F.nchunks = F.nframes;
    double tt = fit_now_s();
    if (fit_parallel_for(F.nchunks, F.nchunks, track_chunk, &F)) {
        for (int c = 0; c < F.nchunks; c++)
            if (F.chunk_err[c].message[0]) {
                *err = F.chunk_err[c];
                break;
            }
        goto done;
    }
    res->tracking_time_s = fit_now_s() - tt;
    if (measure(&F, res, err)) goto done;
    long it = 0;
    for (int f = 0; f < F.nframes; f++)
        it += F.iters[f];
    res->mean_iterations = (double)it / F.nframes;
    res->solver_iterations = it + F.coarse_iterations + res->calibration_iterations;
    res->body = F.body;
    res->nframes = F.nframes;
    res->frame_time = clip->frame_time;
    res->poses = F.poses;
    F.poses = NULL;
    for (int i = 0; i < F.n; i++)
        res->marker_offset[F.tgt[i]] = F.off[i];
    res->time_s = fit_now_s() - t0;
    rc = 0;
done:
    free(F.pos), free(F.poses), free(F.iters), free(F.sample), free(F.coarse);
    if (rc) poise_fit_clip_result_free(res);
    return rc;
}
