/* Clips for the restyle: canonical-rig clips <-> poses, and the transfer of an
 * edit onto the source rig (poise/restyle.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poise/restyle.h"

#define CM_PER_M 100.0

int poise_restyle_canonical_map(const poise_clip *clip,
                                int map[POISE_JOINT_COUNT + POISE_END_COUNT]) {
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        map[j] = poise_clip_find_joint(clip, poise_joint_name(j));
        if (map[j] < 0 || clip->joints[map[j]].is_end_site) return 0;
        if (j > 0 && clip->joints[map[j]].parent != map[poise_joint_parent(j)]) return 0;
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        map[POISE_JOINT_COUNT + e] = -1;
        int parent = map[poise_end_site_parent(e)];
        for (int k = 0; k < clip->njoints; k++)
            if (clip->joints[k].is_end_site && clip->joints[k].parent == parent)
                map[POISE_JOINT_COUNT + e] = k;
    }
    return 1;
}

int poise_restyle_canonical_read(const poise_clip *clip, const int *map, poise_body *body,
                                 poise_pose *poses, poise_error *err) {
    double s = poise_unit_scale_m(clip->unit);
    poise_body tmp;
    for (int pass = 0; pass < 2; pass++) {
        /* Pass 0 finds the height, pass 1 scales the feet and masses to it. */
        double h = pass ? poise_body_rest_height(&tmp) : 1.7;
        if (poise_body_init(&tmp, h, err))
            return poise_error_prefix(err, "canonical clip: rest height");
        /* The foot's monitor points (support polygon) scale with its length, as
         * the fit's body does (poise_body_set_length). */
        for (int side = 0; pass && side < 2; side++) {
            int k = map[POISE_JOINT_COUNT + (side ? POISE_END_TOE_R : POISE_END_TOE_L)];
            if (k < 0) continue;
            const double *o = clip->joints[k].offset;
            double len = s * sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
            if (len > 1e-3 &&
                poise_body_set_length(&tmp, side ? POISE_BONE_FOOT_R : POISE_BONE_FOOT_L, len, err))
                return poise_error_prefix(err, "canonical clip: foot");
        }
        for (int j = 0; j < POISE_JOINT_COUNT; j++) {
            const double *o = clip->joints[map[j]].offset;
            tmp.offset[j] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
        }
        for (int e = 0; e < POISE_END_COUNT; e++) {
            int k = map[POISE_JOINT_COUNT + e];
            if (k < 0) continue;
            const double *o = clip->joints[k].offset;
            tmp.end_offset[e] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
        }
    }
    tmp.height = poise_body_rest_height(&tmp);
    poise_body_update_mass(&tmp);
    poise_xform *world = malloc(sizeof *world * (size_t)clip->njoints);
    if (!world) return poise_error_set(err, "canonical clip: out of memory");
    for (int f = 0; f < clip->nframes; f++) {
        poise_pose *p = &poses[f];
        memset(p, 0, sizeof *p);
        poise_clip_world(clip, f, world);
        p->root_pos = world[map[POISE_PELVIS]].pos;
        p->root_rot = world[map[POISE_PELVIS]].rot;
        for (int j = 1; j < POISE_JOINT_COUNT; j++)
            poise_pose_set_joint_rotation(p, j, poise_clip_local(clip, f, map[j]).rot);
    }
    free(world);
    *body = tmp;
    return 0;
}

int poise_restyle_canonical_clip(const poise_body *b, const poise_pose *poses, int n,
                                 double frame_time, poise_clip *clip, poise_error *err) {
    poise_clip_init(clip);
    int nj = POISE_JOINT_COUNT + POISE_END_COUNT;
    int index_of[POISE_JOINT_COUNT];
    clip->joints = calloc((size_t)nj, sizeof *clip->joints);
    clip->motion = malloc(sizeof(double) * (size_t)n * (3 + 3 * POISE_JOINT_COUNT));
    if (!clip->joints || !clip->motion) {
        poise_clip_free(clip);
        return poise_error_set(err, "canonical clip: out of memory");
    }
    int i = 0, ch = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        poise_clip_joint *J = &clip->joints[i];
        index_of[j] = i++;
        J->name = strdup(poise_joint_name(j));
        J->parent = j ? index_of[poise_joint_parent(j)] : -1;
        J->offset[0] = b->offset[j].x * CM_PER_M, J->offset[1] = b->offset[j].y * CM_PER_M;
        J->offset[2] = b->offset[j].z * CM_PER_M;
        J->first_channel = ch;
        static const poise_channel c6[6] = {POISE_CH_XPOS, POISE_CH_YPOS, POISE_CH_ZPOS,
                                            POISE_CH_ZROT, POISE_CH_XROT, POISE_CH_YROT};
        int k = j == POISE_PELVIS ? 0 : 3;
        J->nchannels = 6 - k;
        memcpy(J->channels, c6 + k, sizeof(poise_channel) * (size_t)J->nchannels);
        ch += J->nchannels;
        for (int e = 0; e < POISE_END_COUNT; e++) {
            if (poise_end_site_parent(e) != j) continue;
            poise_clip_joint *E = &clip->joints[i++];
            E->name = strdup(poise_end_site_name(e));
            E->parent = index_of[j];
            E->is_end_site = 1;
            E->offset[0] = b->end_offset[e].x * CM_PER_M;
            E->offset[1] = b->end_offset[e].y * CM_PER_M;
            E->offset[2] = b->end_offset[e].z * CM_PER_M;
            if (!E->name) break;
        }
        if (!J->name) break;
    }
    for (int k = 0; k < i; k++)
        if (!clip->joints[k].name) {
            clip->njoints = nj;
            poise_clip_free(clip);
            return poise_error_set(err, "canonical clip: out of memory");
        }
    clip->njoints = nj;
    clip->nchannels = ch;
    clip->nframes = n;
    clip->frame_time = frame_time;
    clip->unit = POISE_UNIT_CM;
    clip->unit_detected = 0;
    double prev[3] = {0, 0, 0};
    for (int f = 0; f < n; f++) {
        double *row = clip->motion + (size_t)f * (size_t)ch;
        const poise_pose *p = &poses[f];
        row[0] = p->root_pos.x * CM_PER_M, row[1] = p->root_pos.y * CM_PER_M;
        row[2] = p->root_pos.z * CM_PER_M;
        double e[3];
        poise_quat_to_euler_near(p->root_rot, POISE_ORDER_ZXY, prev, e);
        memcpy(prev, e, sizeof prev);
        for (int a = 0; a < 3; a++)
            row[3 + a] = e[a] / POISE_DEG;
        for (int j = 1; j < POISE_JOINT_COUNT; j++) {
            double *r = row + clip->joints[index_of[j]].first_channel;
            static const int axes[3] = {2, 0, 1}; /* Z X Y */
            for (int a = 0; a < 3; a++) {
                int d = poise_joint_dof(j, axes[a]);
                r[a] = d >= 0 ? p->angle[d - 6] / POISE_DEG : 0.0;
            }
        }
    }
    return 0;
}

/* Euler order of a joint's three rotation channels; -1 if it has not three. */
static int rotation_order(const poise_clip_joint *J, int col[3]) {
    int ax[3], k = 0;
    for (int c = 0; c < J->nchannels; c++)
        if (J->channels[c] >= POISE_CH_XROT) {
            if (k == 3) return -1;
            ax[k] = (int)J->channels[c] - POISE_CH_XROT;
            col[k++] = J->first_channel + c;
        }
    if (k != 3) return -1;
    for (int o = 0; o < 6; o++) {
        int t[3];
        poise_euler_axes((poise_euler_order)o, t);
        if (t[0] == ax[0] && t[1] == ax[1] && t[2] == ax[2]) return o;
    }
    return -1;
}

static int pose_joint_changed(const poise_pose *a, const poise_pose *b, int j) {
    if (j == POISE_PELVIS)
        return memcmp(&a->root_pos, &b->root_pos, sizeof a->root_pos) ||
               memcmp(&a->root_rot, &b->root_rot, sizeof a->root_rot);
    int d0 = poise_joint_first_dof(j) - 6, nd = poise_joint_dof_count(j);
    return memcmp(&a->angle[d0], &b->angle[d0], sizeof(double) * (size_t)nd) != 0;
}

int poise_restyle_transfer(const poise_clip *src, const int *map, const poise_body *body,
                           const poise_pose *base, const poise_pose *edited, int n, poise_clip *dst,
                           poise_error *err) {
    if (n != src->nframes)
        return poise_error_set(err, "transfer: %d poses for a clip of %d frames", n, src->nframes);
    if (map[POISE_PELVIS] < 0) return poise_error_set(err, "transfer: the pelvis is not mapped");
    /* The joint that carries the translation: the pelvis's source joint or its
     * nearest ancestor with position channels. */
    int mover = map[POISE_PELVIS];
    for (;;) {
        const poise_clip_joint *J = &src->joints[mover];
        int has_pos = 0;
        for (int c = 0; c < J->nchannels; c++)
            has_pos |= J->channels[c] <= POISE_CH_ZPOS;
        if (has_pos || J->parent < 0) break;
        mover = J->parent;
    }
    /* Which canonical joint (if any) each source joint plays. */
    int *plays = malloc(sizeof(int) * (size_t)src->njoints);
    poise_xform *W = malloc(sizeof *W * (size_t)src->njoints);
    poise_xform *W2 = malloc(sizeof *W2 * (size_t)src->njoints);
    if (!plays || !W || !W2) {
        free(plays), free(W), free(W2);
        return poise_error_set(err, "transfer: out of memory");
    }
    for (int k = 0; k < src->njoints; k++)
        plays[k] = -1;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        if (map[j] >= 0) plays[map[j]] = j;
    if (poise_clip_copy(dst, src, err)) {
        free(plays), free(W), free(W2);
        return -1;
    }
    double s = poise_unit_scale_m(src->unit);
    int status = 0;
    for (int f = 0; f < n && !status; f++) {
        int changed[POISE_JOINT_COUNT], any = 0;
        for (int j = 0; j < POISE_JOINT_COUNT; j++)
            any |= changed[j] = map[j] >= 0 && pose_joint_changed(&base[f], &edited[f], j);
        if (!any) continue;
        poise_fk fa, fb;
        poise_fk_compute(body, &base[f], &fa);
        poise_fk_compute(body, &edited[f], &fb);
        poise_clip_world(src, f, W);
        double *row = dst->motion + (size_t)f * (size_t)dst->nchannels;
        for (int k = 0; k < src->njoints; k++) {
            const poise_clip_joint *J = &src->joints[k];
            poise_xform local = poise_clip_local(src, f, k);
            poise_xform parent = J->parent >= 0 ? W2[J->parent] : poise_xform_identity();
            int j = plays[k];
            int write_rot = j >= 0 && changed[j];
            int write_pos = k == mover && changed[POISE_PELVIS];
            if (!write_rot && !write_pos) {
                W2[k] = poise_xform_mul(parent, local);
                continue;
            }
            poise_xform target = W[k];
            if (k == mover) {
                /* Rigid change of the pelvis, applied to the mover's frame. */
                poise_xform d = poise_xform_mul(fb.joint[POISE_PELVIS],
                                                poise_xform_inverse(fa.joint[POISE_PELVIS]));
                target = poise_xform_mul(d, W[k]);
                if (k != map[POISE_PELVIS]) target.rot = W[k].rot, write_rot = 0;
            }
            if (write_rot && j >= 0) {
                poise_quat d = poise_quat_mul(fb.joint[j].rot, poise_quat_conj(fa.joint[j].rot));
                target.rot = poise_quat_normalize(poise_quat_mul(d, W[k].rot));
            }
            poise_xform nl = poise_xform_mul(poise_xform_inverse(parent), target);
            if (write_rot || (k == mover && k == map[POISE_PELVIS])) {
                int col[3];
                int order = rotation_order(J, col);
                if (order < 0) {
                    status = poise_error_set(err,
                                             "transfer: source joint '%s' has not three rotation "
                                             "channels; cannot write its edit",
                                             J->name);
                    break;
                }
                double near[3], e[3];
                for (int a = 0; a < 3; a++)
                    near[a] = row[col[a]] * POISE_DEG;
                poise_quat_to_euler_near(nl.rot, (poise_euler_order)order, near, e);
                for (int a = 0; a < 3; a++)
                    row[col[a]] = e[a] / POISE_DEG;
            } else
                nl.rot = local.rot;
            if (write_pos) {
                for (int c = 0; c < J->nchannels; c++)
                    if (J->channels[c] <= POISE_CH_ZPOS)
                        row[J->first_channel + c] = poise_v3_get(nl.pos, (int)J->channels[c]) / s;
                /* Axes without a channel keep the OFFSET: nothing to write. */
            } else
                nl.pos = local.pos;
            W2[k] = poise_xform_mul(parent, nl);
        }
    }
    free(plays), free(W), free(W2);
    if (status) poise_clip_free(dst);
    return status;
}
