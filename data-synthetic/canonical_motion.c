/* Canonical-rig clips <-> canonical body poses. */
#define _POSIX_C_SOURCE 200809L
#include "canonical_motion.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/bvh.h"

#define CM_PER_M 100.0

/* Joint order of the clip: canonical joints with end sites after their parents. */
typedef struct rig_entry {
    int joint; /* poise_joint, or -1 for an end site */
    int end;   /* poise_end_site when joint == -1 */
} rig_entry;

static int rig_order(rig_entry out[POISE_JOINT_COUNT + POISE_END_COUNT]) {
    int n = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        out[n].joint = j, out[n].end = -1, n++;
        for (int e = 0; e < POISE_END_COUNT; e++)
            if (poise_end_site_parent(e) == j) out[n].joint = -1, out[n].end = e, n++;
    }
    return n;
}

int poise_canonical_clip_from_poses(const poise_body *b, const poise_pose *poses, int n,
                                    double frame_time, poise_clip *clip, poise_error *err) {
    poise_clip_init(clip);
    rig_entry order[POISE_JOINT_COUNT + POISE_END_COUNT];
    int nj = rig_order(order);
    int index_of[POISE_JOINT_COUNT];
    clip->joints = calloc((size_t)nj, sizeof *clip->joints);
    clip->motion = malloc(sizeof(double) * (size_t)n * (3 + 3 * POISE_JOINT_COUNT));
    if (!clip->joints || !clip->motion) {
        poise_clip_free(clip);
        return poise_error_set(err, "truth clip: out of memory");
    }
    clip->njoints = nj;
    int ch = 0;
    for (int i = 0; i < nj; i++) {
        poise_clip_joint *J = &clip->joints[i];
        poise_vec3 off;
        if (order[i].joint >= 0) {
            int j = order[i].joint;
            index_of[j] = i;
            J->name = strdup(poise_joint_name(j));
            J->parent = j ? index_of[poise_joint_parent(j)] : -1;
            off = b->offset[j];
            J->first_channel = ch;
            if (j == POISE_PELVIS) {
                static const poise_channel c6[6] = {POISE_CH_XPOS, POISE_CH_YPOS, POISE_CH_ZPOS,
                                                    POISE_CH_ZROT, POISE_CH_XROT, POISE_CH_YROT};
                memcpy(J->channels, c6, sizeof c6);
                J->nchannels = 6;
            } else {
                J->channels[0] = POISE_CH_ZROT, J->channels[1] = POISE_CH_XROT;
                J->channels[2] = POISE_CH_YROT;
                J->nchannels = 3;
            }
            ch += J->nchannels;
        } else {
            int e = order[i].end;
            char name[64];
            snprintf(name, sizeof name, "%s_end", poise_end_site_name(e));
            J->name = strdup(name);
            J->parent = index_of[poise_end_site_parent(e)];
            J->is_end_site = 1;
            off = b->end_offset[e];
        }
        if (!J->name) {
            poise_clip_free(clip);
            return poise_error_set(err, "truth clip: out of memory");
        }
        J->offset[0] = off.x * CM_PER_M, J->offset[1] = off.y * CM_PER_M;
        J->offset[2] = off.z * CM_PER_M;
    }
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

/* Canonical joint -> clip joint index (or -1 with err). */
static int map_joints(const poise_clip *clip, int map[POISE_JOINT_COUNT], poise_error *err) {
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        map[j] = poise_clip_find_joint(clip, poise_joint_name(j));
        if (map[j] < 0)
            return poise_error_set(err, "not a canonical-rig clip: no joint named '%s'",
                                   poise_joint_name(j));
    }
    return 0;
}

int poise_canonical_poses_from_clip(const poise_clip *clip, poise_pose *out, poise_error *err) {
    int map[POISE_JOINT_COUNT];
    if (map_joints(clip, map, err)) return -1;
    for (int f = 0; f < clip->nframes; f++) {
        poise_pose *p = &out[f];
        memset(p, 0, sizeof *p);
        poise_xform root = poise_clip_local(clip, f, map[POISE_PELVIS]);
        p->root_pos = root.pos;
        p->root_rot = root.rot;
        for (int j = 1; j < POISE_JOINT_COUNT; j++)
            poise_pose_set_joint_rotation(p, j, poise_clip_local(clip, f, map[j]).rot);
    }
    return 0;
}

int poise_canonical_body_from_clip(const poise_clip *clip, poise_body *b, poise_error *err) {
    int map[POISE_JOINT_COUNT];
    if (map_joints(clip, map, err)) return -1;
    double s = poise_unit_scale_m(clip->unit);
    poise_body tmp;
    if (poise_body_init(&tmp, 1.7, err)) return -1;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        const double *o = clip->joints[map[j]].offset;
        tmp.offset[j] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        int parent = map[poise_end_site_parent(e)];
        for (int k = 0; k < clip->njoints; k++)
            if (clip->joints[k].is_end_site && clip->joints[k].parent == parent) {
                const double *o = clip->joints[k].offset;
                tmp.end_offset[e] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
            }
    }
    tmp.height = poise_body_rest_height(&tmp);
    poise_body_update_mass(&tmp);
    *b = tmp;
    return 0;
}

int poise_canonical_motion_load(const char *path, const poise_body *body, poise_motion *out,
                                poise_error *err) {
    (void)body;
    memset(out, 0, sizeof *out);
    poise_clip clip;
    if (poise_bvh_read(path, NULL, &clip, err)) return -1;
    if (clip.nframes < 1) {
        poise_clip_free(&clip);
        return poise_error_set(err, "%s: the clip has no frames", path);
    }
    out->poses = malloc(sizeof *out->poses * (size_t)clip.nframes);
    if (!out->poses) {
        poise_clip_free(&clip);
        return poise_error_set(err, "%s: out of memory", path);
    }
    if (poise_canonical_poses_from_clip(&clip, out->poses, err)) {
        poise_error_prefix(err, "%s", path);
        poise_clip_free(&clip);
        poise_motion_free(out);
        return -1;
    }
    out->nposes = clip.nframes;
    out->frame_time = clip.frame_time;
    poise_clip_free(&clip);
    return 0;
}
