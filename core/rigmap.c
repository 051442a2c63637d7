/* Rig maps: shared helpers, consistency check, queries, automatic choice and the
 * standing-height estimate. Presets: rigmap_presets.c; heuristic:
 * rigmap_heuristic.c; map files: rigmap_json.c. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poise/rigmap.h"
#include "rigmap_internal.h"

void poise_rigmap_clear(poise_rigmap *map) {
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        map->source[t] = POISE_RIGMAP_NONE;
    map->method = "none";
    map->is_preset = 0;
    map->overrides = 0;
}

const char *poise_rigmap_target_name(int target) {
    if (target < 0 || target >= POISE_RIGMAP_TARGET_COUNT) return NULL;
    if (target < POISE_JOINT_COUNT) return poise_joint_name(target);
    return poise_end_site_name(target - POISE_JOINT_COUNT);
}

int poise_rigmap_target_from_name(const char *name) {
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        const char *n = poise_rigmap_target_name(t);
        if (n && !strcmp(n, name)) return t;
    }
    return -1;
}

const char *rigmap_base_name(const char *name) {
    const char *colon = strrchr(name, ':');
    return colon ? colon + 1 : name;
}

int rigmap_name_eq(const char *clip_name, const char *want) {
    const char *a = rigmap_base_name(clip_name);
    for (; *a && *want; a++, want++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*want)) return 0;
    return !*a && !*want;
}

int rigmap_is_below(const poise_clip *clip, int s, int a) {
    if (s < 0 || a < 0 || s >= clip->njoints) return 0;
    for (int p = clip->joints[s].parent; p >= 0; p = clip->joints[p].parent)
        if (p == a) return 1;
    return 0;
}

int rigmap_target_parent(int target) {
    if (target < POISE_JOINT_COUNT) return poise_joint_parent(target);
    return poise_end_site_parent(target - POISE_JOINT_COUNT);
}

int rigmap_mapped_ancestor(const poise_rigmap *map, int target) {
    for (int a = rigmap_target_parent(target); a >= 0; a = rigmap_target_parent(a))
        if (map->source[a] != POISE_RIGMAP_NONE) return a;
    return -1;
}

int rigmap_tip(const poise_clip *clip, int j) {
    for (int k = j + 1; k < clip->njoints; k++) {
        const poise_clip_joint *c = &clip->joints[k];
        if (c->parent != j || !c->is_end_site) continue;
        if (fabs(c->offset[0]) + fabs(c->offset[1]) + fabs(c->offset[2]) > 0) return k;
    }
    return j;
}

int rigmap_is_left(int t) {
    return (t >= POISE_COLLAR_L && t <= POISE_WRIST_L) ||
           (t >= POISE_HIP_L && t <= POISE_ANKLE_L) || t == POISE_RIGMAP_END(POISE_END_HAND_L) ||
           t == POISE_RIGMAP_END(POISE_END_TOE_L);
}

int rigmap_mirror(int t) {
    if (t >= POISE_COLLAR_L && t <= POISE_WRIST_L) return t + (POISE_COLLAR_R - POISE_COLLAR_L);
    if (t >= POISE_HIP_L && t <= POISE_ANKLE_L) return t + (POISE_HIP_R - POISE_HIP_L);
    if (t == POISE_RIGMAP_END(POISE_END_HAND_L)) return POISE_RIGMAP_END(POISE_END_HAND_R);
    if (t == POISE_RIGMAP_END(POISE_END_TOE_L)) return POISE_RIGMAP_END(POISE_END_TOE_R);
    return t;
}

int poise_rigmap_check(const poise_clip *clip, const poise_rigmap *map, poise_error *err) {
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        int s = map->source[t];
        if (s == POISE_RIGMAP_NONE) continue;
        const char *tn = poise_rigmap_target_name(t);
        if (s < 0 || s >= clip->njoints)
            return poise_error_set(err,
                                   "rig map: %s -> joint index %d is not in the clip (%d joints)",
                                   tn, s, clip->njoints);
        const char *sn = clip->joints[s].name;
        if (t < POISE_JOINT_COUNT && clip->joints[s].is_end_site)
            return poise_error_set(err,
                                   "rig map: %s -> '%s' is an End Site; a canonical joint needs "
                                   "a source joint that can rotate",
                                   tn, sn);
        int a = rigmap_mapped_ancestor(map, t);
        if (a >= 0 && !rigmap_is_below(clip, s, map->source[a]))
            return poise_error_set(
                err, "rig map: %s -> '%s' is not below %s -> '%s' in the hierarchy", tn, sn,
                poise_rigmap_target_name(a), clip->joints[map->source[a]].name);
        if (t >= POISE_JOINT_COUNT) continue;
        for (int u = 0; u < t; u++)
            if (map->source[u] == s)
                return poise_error_set(err, "rig map: '%s' plays both %s and %s", sn,
                                       poise_rigmap_target_name(u), tn);
    }
    return 0;
}

int poise_rigmap_unmapped_joints(const poise_rigmap *map, int *out) {
    int n = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        if (map->source[j] == POISE_RIGMAP_NONE) out[n++] = j;
    return n;
}

int poise_rigmap_unmapped_end_sites(const poise_rigmap *map, int *out) {
    int n = 0;
    for (int e = 0; e < POISE_END_COUNT; e++)
        if (map->source[POISE_RIGMAP_END(e)] == POISE_RIGMAP_NONE) out[n++] = e;
    return n;
}

static int count_joints(const poise_rigmap *map) {
    int n = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        n += map->source[j] != POISE_RIGMAP_NONE;
    return n;
}

int poise_rigmap_guess(const poise_clip *clip, poise_rigmap *map) {
    for (int i = 0; i < poise_rigmap_preset_count(); i++)
        if (!poise_rigmap_from_preset(clip, poise_rigmap_preset_name(i), map, NULL))
            return count_joints(map);
    return poise_rigmap_heuristic(clip, map);
}

/* ---- standing height ---- */

/* Winter's anthropometric table, as fractions of stature: hip joint (greater
 * trochanter) 0.530, ankle 0.039, so hip-to-ankle is 0.491; the skull base sits
 * about 0.10 below the crown. */
#define HIP_TO_ANKLE_FRACTION 0.491
#define CROWN_ABOVE_HEAD_FRACTION 0.10
#define MAX_HEIGHT_SAMPLES 256
#define RIGMAP_PI 3.14159265358979323846

static double dist3(poise_vec3 a, poise_vec3 b) {
    double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Leg estimate from bone lengths, which no rotation changes. Measured at frame 0
 * (when there is one) rather than at rest, because rigs such as Bandai's carry the
 * real bone translations in position channels, not only in OFFSET. */
static double legs_estimate(const poise_clip *clip, const poise_rigmap *map,
                            const poise_xform *world) {
    static const int chains[2][3] = {{POISE_HIP_L, POISE_KNEE_L, POISE_ANKLE_L},
                                     {POISE_HIP_R, POISE_KNEE_R, POISE_ANKLE_R}};
    double sum = 0;
    int sides = 0;
    (void)clip;
    for (int s = 0; s < 2; s++) {
        int h = map->source[chains[s][0]], k = map->source[chains[s][1]],
            a = map->source[chains[s][2]];
        if (h < 0 || k < 0 || a < 0) continue;
        sum += dist3(world[h].pos, world[k].pos) + dist3(world[k].pos, world[a].pos);
        sides++;
    }
    return sides ? sum / sides / HIP_TO_ANKLE_FRACTION : NAN;
}

/* Top-to-floor vertical extent of one pose (metres). */
static double pose_extent(const poise_xform *world, int top, const int *feet, int nfeet) {
    double floor_y = INFINITY;
    for (int k = 0; k < nfeet; k++)
        if (world[feet[k]].pos.y < floor_y) floor_y = world[feet[k]].pos.y;
    return world[top].pos.y - floor_y;
}

/* Angle (radians) between the direction a -> b and a unit axis (0, dir_y, 0). */
static double angle_from_vertical(poise_vec3 a, poise_vec3 b, double dir_y) {
    double d = dist3(a, b);
    if (!(d > 0)) return RIGMAP_PI;
    double c = (b.y - a.y) * dir_y / d;
    return acos(c > 1 ? 1 : c < -1 ? -1 : c);
}

/* The rest pose counts as a standing pose only when it looks like one: pelvis to
 * top within 30 degrees of +Y and every mapped hip-to-ankle within 30 degrees of
 * -Y (T- and A-poses pass; Bandai's bones-along-X pose does not). */
static int rest_is_upright(const poise_rigmap *map, const poise_xform *rest, int top) {
    const double limit = 30.0 * RIGMAP_PI / 180.0;
    int pelvis = map->source[POISE_PELVIS];
    if (pelvis < 0 || angle_from_vertical(rest[pelvis].pos, rest[top].pos, 1) > limit) return 0;
    static const int legs[2][2] = {{POISE_HIP_L, POISE_ANKLE_L}, {POISE_HIP_R, POISE_ANKLE_R}};
    int nlegs = 0;
    for (int s = 0; s < 2; s++) {
        int h = map->source[legs[s][0]], a = map->source[legs[s][1]];
        if (h < 0 || a < 0) continue;
        if (angle_from_vertical(rest[h].pos, rest[a].pos, -1) > limit) return 0;
        nlegs++;
    }
    return nlegs > 0;
}

int poise_rigmap_height_m(const poise_clip *clip, const poise_rigmap *map, poise_rigmap_height *out,
                          poise_error *err) {
    out->height_m = out->measured_m = out->legs_m = NAN;
    out->top_is_head_top = 0;
    out->frame = -1;
    out->source = "none";
    int top = map->source[POISE_RIGMAP_END(POISE_END_HEAD)];
    out->top_is_head_top = top >= 0;
    if (top < 0) top = map->source[POISE_HEAD];
    static const int feet_targets[] = {POISE_ANKLE_L, POISE_ANKLE_R,
                                       POISE_RIGMAP_END(POISE_END_TOE_L),
                                       POISE_RIGMAP_END(POISE_END_TOE_R)};
    int feet[4], nfeet = 0;
    for (int i = 0; i < 4; i++)
        if (map->source[feet_targets[i]] >= 0) feet[nfeet++] = map->source[feet_targets[i]];

    poise_xform *world = malloc(sizeof(*world) * (size_t)(clip->njoints ? clip->njoints : 1));
    if (!world) return poise_error_set(err, "height: out of memory");

    poise_clip_world(clip, clip->nframes > 0 ? 0 : -1, world);
    out->legs_m = legs_estimate(clip, map, world);

    if (top >= 0 && nfeet > 0) {
        double best = -INFINITY;
        int best_frame = -1;
        poise_clip_world(clip, -1, world);
        if (clip->nframes == 0 || rest_is_upright(map, world, top)) {
            best = pose_extent(world, top, feet, nfeet);
            best_frame = -1;
        }
        /* Evenly spaced frames including the first and the last. */
        int nsamples = clip->nframes < MAX_HEIGHT_SAMPLES ? clip->nframes : MAX_HEIGHT_SAMPLES;
        for (int i = 0; i < nsamples; i++) {
            int f = nsamples > 1 ? (int)((long)i * (clip->nframes - 1) / (nsamples - 1)) : 0;
            poise_clip_world(clip, f, world);
            double h = pose_extent(world, top, feet, nfeet);
            if (isfinite(h) && h > best) {
                best = h;
                best_frame = f;
            }
        }
        if (isfinite(best) && best > 0) {
            out->measured_m = best;
            out->frame = best_frame;
        }
    }
    free(world);

    double measured = out->measured_m;
    if (!out->top_is_head_top && isfinite(measured)) {
        if (isfinite(out->legs_m))
            measured += CROWN_ABOVE_HEAD_FRACTION * out->legs_m;
        else
            measured = NAN; /* cannot add the crown without a scale */
    }
    /* A measurement is trusted only when the performer stood upright in some frame:
     * the top at least 0.6 statures above the feet by the leg estimate. */
    int upright = isfinite(measured) && (!isfinite(out->legs_m) || measured > 0.6 * out->legs_m);
    if (upright) {
        out->height_m = measured;
        out->source = out->top_is_head_top ? "head_top" : "head+crown";
    } else if (isfinite(out->legs_m)) {
        out->height_m = out->legs_m;
        out->source = "legs";
    }
    if (!isfinite(out->height_m))
        return poise_error_set(err, "height: the rig map has neither a head with a foot nor "
                                    "a complete leg (hip, knee, ankle)");
    return 0;
}
