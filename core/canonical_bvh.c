/* The canonical BVH rig (poise/canonical_bvh.h). */
#include "poise/canonical_bvh.h"

#include <stdlib.h>
#include <string.h>

#include "poise/bvh.h"

/* Joint order of the clip: body joints with end sites after their chain's last
 * joint. Entries >= POISE_JOINT_COUNT are end sites (value - JOINT_COUNT). */
static const int rig_order[POISE_JOINT_COUNT + POISE_END_COUNT] = {
    POISE_PELVIS,
    POISE_ABDOMEN,
    POISE_CHEST,
    POISE_NECK,
    POISE_HEAD,
    POISE_JOINT_COUNT + POISE_END_HEAD,
    POISE_COLLAR_L,
    POISE_SHOULDER_L,
    POISE_ELBOW_L,
    POISE_WRIST_L,
    POISE_JOINT_COUNT + POISE_END_HAND_L,
    POISE_COLLAR_R,
    POISE_SHOULDER_R,
    POISE_ELBOW_R,
    POISE_WRIST_R,
    POISE_JOINT_COUNT + POISE_END_HAND_R,
    POISE_HIP_L,
    POISE_KNEE_L,
    POISE_ANKLE_L,
    POISE_JOINT_COUNT + POISE_END_TOE_L,
    POISE_HIP_R,
    POISE_KNEE_R,
    POISE_ANKLE_R,
    POISE_JOINT_COUNT + POISE_END_TOE_R};
#define RIG_COUNT (POISE_JOINT_COUNT + POISE_END_COUNT)

static char *dup(const char *s) {
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

int poise_canonical_clip(const poise_body *b, const poise_pose *poses, int nframes,
                         double frame_time, poise_unit unit, poise_clip *clip, poise_error *err) {
    poise_clip_init(clip);
    if (nframes < 1) return poise_error_set(err, "canonical clip: no frames");
    double k = 1.0 / poise_unit_scale_m(unit);
    clip->njoints = RIG_COUNT;
    clip->joints = calloc(RIG_COUNT, sizeof *clip->joints);
    if (!clip->joints) return poise_error_set(err, "out of memory");
    int index_of[POISE_JOINT_COUNT];
    int col = 0;
    for (int r = 0; r < RIG_COUNT; r++) {
        poise_clip_joint *J = &clip->joints[r];
        int id = rig_order[r];
        if (id >= POISE_JOINT_COUNT) {
            int e = id - POISE_JOINT_COUNT;
            J->name = dup(poise_end_site_name(e));
            J->parent = index_of[poise_end_site_parent(e)];
            J->is_end_site = 1;
            poise_vec3 o = b->end_offset[e];
            J->offset[0] = o.x * k, J->offset[1] = o.y * k, J->offset[2] = o.z * k;
            J->first_channel = col;
        } else {
            index_of[id] = r;
            J->name = dup(poise_joint_name(id));
            J->parent = id == POISE_PELVIS ? -1 : index_of[poise_joint_parent(id)];
            poise_vec3 o = b->offset[id];
            J->offset[0] = o.x * k, J->offset[1] = o.y * k, J->offset[2] = o.z * k;
            J->first_channel = col;
            int n = 0;
            if (id == POISE_PELVIS) {
                J->channels[n++] = POISE_CH_XPOS;
                J->channels[n++] = POISE_CH_YPOS;
                J->channels[n++] = POISE_CH_ZPOS;
            }
            static const poise_channel rot[3] = {POISE_CH_ZROT, POISE_CH_XROT, POISE_CH_YROT};
            for (int a = 0; a < 3; a++)
                J->channels[n++] = rot[a]; /* every joint: Z X Y, missing axes stay 0 */
            J->nchannels = n;
            col += n;
        }
        if (!J->name) {
            poise_clip_free(clip);
            return poise_error_set(err, "out of memory");
        }
    }
    clip->nchannels = col;
    clip->nframes = nframes;
    clip->frame_time = frame_time;
    clip->unit = unit;
    clip->motion = malloc(sizeof(double) * (size_t)nframes * (size_t)col);
    if (!clip->motion) {
        poise_clip_free(clip);
        return poise_error_set(err, "out of memory");
    }
    double prev[3] = {0, 0, 0};
    for (int f = 0; f < nframes; f++) {
        const poise_pose *p = &poses[f];
        double *row = clip->motion + (size_t)f * col;
        for (int r = 0; r < RIG_COUNT; r++) {
            const poise_clip_joint *J = &clip->joints[r];
            int id = rig_order[r];
            if (J->is_end_site) continue;
            double *v = row + J->first_channel;
            if (id == POISE_PELVIS) {
                double e[3];
                poise_quat_to_euler_near(p->root_rot, POISE_ORDER_ZXY, prev, e);
                memcpy(prev, e, sizeof prev);
                v[0] = p->root_pos.x * k, v[1] = p->root_pos.y * k, v[2] = p->root_pos.z * k;
                v[3] = e[0] / POISE_DEG, v[4] = e[1] / POISE_DEG, v[5] = e[2] / POISE_DEG;
                continue;
            }
            for (int c = 0; c < J->nchannels; c++) {
                int ax = J->channels[c] == POISE_CH_XROT   ? 0
                         : J->channels[c] == POISE_CH_YROT ? 1
                                                           : 2;
                int d = poise_joint_dof(id, ax);
                v[c] = d >= 0 ? p->angle[d - 6] / POISE_DEG : 0.0;
            }
        }
    }
    return 0;
}

/* Clip joint index of every canonical joint, found by name. */
static int find_joints(const poise_clip *clip, int idx[POISE_JOINT_COUNT], poise_error *err) {
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        idx[j] = poise_clip_find_joint(clip, poise_joint_name(j));
        if (idx[j] < 0)
            return poise_error_set(err,
                                   "clip is not the canonical rig: joint '%s' missing "
                                   "(convert it with the fit first)",
                                   poise_joint_name(j));
    }
    return 0;
}

int poise_canonical_poses(const poise_clip *clip, poise_pose *poses, poise_error *err) {
    int idx[POISE_JOINT_COUNT];
    if (find_joints(clip, idx, err)) return -1;
    poise_xform *world = malloc(sizeof(poise_xform) * (size_t)clip->njoints);
    if (!world) return poise_error_set(err, "out of memory");
    for (int f = 0; f < clip->nframes; f++) {
        poise_pose *p = &poses[f];
        memset(p, 0, sizeof *p);
        poise_clip_world(clip, f, world);
        p->root_pos = world[idx[POISE_PELVIS]].pos;
        p->root_rot = world[idx[POISE_PELVIS]].rot;
        for (int j = 1; j < POISE_JOINT_COUNT; j++)
            poise_pose_set_joint_rotation(p, j, poise_clip_local(clip, f, idx[j]).rot);
    }
    free(world);
    return 0;
}

/* Offsets and end offsets of a body from the clip (metres); the root's rest
 * position from the legs when the clip's root OFFSET is 0 0 0 (see the header). */
static void read_offsets(const poise_clip *clip, const int idx[POISE_JOINT_COUNT], poise_body *b) {
    double s = poise_unit_scale_m(clip->unit);
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        const double *o = clip->joints[idx[j]].offset;
        b->offset[j] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        int parent = idx[poise_end_site_parent(e)];
        for (int k = 0; k < clip->njoints; k++)
            if (clip->joints[k].is_end_site && clip->joints[k].parent == parent) {
                const double *o = clip->joints[k].offset;
                b->end_offset[e] = poise_v3(o[0] * s, o[1] * s, o[2] * s);
            }
    }
    if (poise_v3_norm(b->offset[POISE_PELVIS]) == 0)
        b->offset[POISE_PELVIS].y =
            -(b->offset[POISE_HIP_L].y + b->offset[POISE_KNEE_L].y + b->offset[POISE_ANKLE_L].y +
              b->end_offset[POISE_END_TOE_L].y);
}

int poise_canonical_body(const poise_clip *clip, poise_body *b, poise_error *err) {
    int idx[POISE_JOINT_COUNT];
    if (find_joints(clip, idx, err)) return -1;
    /* Twice: the clip's rest height first, then the defaults (foot monitor
     * points, mass) of a body of that height under the clip's offsets. */
    poise_body tmp;
    if (poise_body_init(&tmp, 1.7, err)) return -1;
    read_offsets(clip, idx, &tmp);
    double H = poise_body_rest_height(&tmp);
    if (poise_body_init(&tmp, H, err)) return poise_error_prefix(err, "canonical rig"), -1;
    read_offsets(clip, idx, &tmp);
    tmp.height = poise_body_rest_height(&tmp);
    poise_body_update_mass(&tmp);
    *b = tmp;
    return 0;
}

int poise_canonical_bvh_write(const char *path, const poise_body *body, const poise_pose *poses,
                              int nframes, double frame_time, poise_error *err) {
    poise_clip clip;
    if (poise_canonical_clip(body, poses, nframes, frame_time, POISE_UNIT_CM, &clip, err))
        return -1;
    int rc = poise_bvh_write(path, &clip, NULL, err);
    poise_clip_free(&clip);
    return rc;
}
