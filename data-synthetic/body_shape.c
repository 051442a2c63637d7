/* The body's drawn shape: capsules sized from the body's proportions, their meshes, and
 * tag poses on their surfaces (render.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

static poise_capsule cap(int segment, int joint, poise_vec3 a, poise_vec3 b, double r) {
    poise_capsule c = {segment, joint, a, b, r};
    return c;
}

int poise_body_capsules(const poise_body *body, poise_capsule out[POISE_CAPSULE_MAX]) {
    const double H = body->height > 0 ? body->height : poise_body_rest_height(body);
    const poise_vec3 *o = body->offset;
    int n = 0;
    /* Trunk: three horizontal capsules (pelvis, abdomen, thorax) so the front surfaces
     * are flat across and curved up-down, like a mannequin's. */
    double hip_x = 0.5 * (o[POISE_HIP_L].x - o[POISE_HIP_R].x);
    out[n++] = cap(POISE_SEG_PELVIS, POISE_PELVIS, poise_v3(0.65 * hip_x, -0.005 * H, 0),
                   poise_v3(-0.65 * hip_x, -0.005 * H, 0), 0.055 * H);
    double ab_y = 0.5 * o[POISE_CHEST].y, ab_z = 0.5 * o[POISE_CHEST].z;
    out[n++] = cap(POISE_SEG_ABDOMEN, POISE_ABDOMEN, poise_v3(0.03 * H, ab_y, ab_z),
                   poise_v3(-0.03 * H, ab_y, ab_z), 0.052 * H);
    double th_y = 0.45 * o[POISE_NECK].y, th_z = 0.45 * o[POISE_NECK].z;
    out[n++] = cap(POISE_SEG_THORAX, POISE_CHEST, poise_v3(0.045 * H, th_y, th_z),
                   poise_v3(-0.045 * H, th_y, th_z), 0.062 * H);
    out[n++] = cap(POISE_SEG_HEAD_NECK, POISE_NECK, poise_v3(0, 0, 0), o[POISE_HEAD], 0.028 * H);
    poise_vec3 top = body->end_offset[POISE_END_HEAD];
    poise_vec3 face = poise_v3(0, 0, 0.012 * H);
    out[n++] = cap(POISE_SEG_HEAD_NECK, POISE_HEAD, poise_v3_add(poise_v3_scale(top, 0.30), face),
                   poise_v3_add(poise_v3_scale(top, 0.55), face), 0.055 * H);
    for (int s = 0; s < 2; s++) {
        int collar = s ? POISE_COLLAR_R : POISE_COLLAR_L;
        int off = s ? POISE_SEG_UPPER_ARM_R - POISE_SEG_UPPER_ARM_L : 0;
        int hand_end = s ? POISE_END_HAND_R : POISE_END_HAND_L;
        out[n++] = cap(POISE_SEG_THORAX, collar, poise_v3(0, 0, 0), o[collar + 1], 0.028 * H);
        out[n++] = cap(POISE_SEG_UPPER_ARM_L + off, collar + 1, poise_v3(0, 0, 0), o[collar + 2],
                       0.026 * H);
        out[n++] =
            cap(POISE_SEG_FOREARM_L + off, collar + 2, poise_v3(0, 0, 0), o[collar + 3], 0.021 * H);
        out[n++] = cap(POISE_SEG_HAND_L + off, collar + 3, poise_v3(0, 0, 0),
                       poise_v3_scale(body->end_offset[hand_end], 0.7), 0.017 * H);
    }
    for (int s = 0; s < 2; s++) {
        int hip = s ? POISE_HIP_R : POISE_HIP_L;
        int off = s ? POISE_SEG_THIGH_R - POISE_SEG_THIGH_L : 0;
        out[n++] = cap(POISE_SEG_THIGH_L + off, hip, poise_v3(0, 0, 0), o[hip + 1], 0.037 * H);
        out[n++] = cap(POISE_SEG_SHANK_L + off, hip + 1, poise_v3(0, 0, 0), o[hip + 2], 0.028 * H);
        /* Foot: resting on the floor plane of the monitor points, heel to toe. */
        poise_vec3 heel = body->monitor[s][POISE_MON_HEEL];
        poise_vec3 toe = body->monitor[s][POISE_MON_TOE];
        double r = 0.022 * H, y = heel.y + r;
        out[n++] = cap(POISE_SEG_FOOT_L + off, hip + 2, poise_v3(heel.x, y, heel.z + r),
                       poise_v3(toe.x, y, toe.z - r), r);
    }
    return n;
}

poise_xform poise_capsule_surface_pose(const poise_capsule *c, double along, double around,
                                       double roll, double standoff) {
    poise_vec3 axis = poise_v3_sub(c->b, c->a);
    poise_vec3 d = poise_v3_norm(axis) > 1e-12 ? poise_v3_normalize(axis) : poise_v3(0, -1, 0);
    poise_vec3 ref = poise_v3(0, 0, 1);
    poise_vec3 e0 = poise_v3_madd(ref, d, -poise_v3_dot(ref, d));
    if (poise_v3_norm(e0) < 1e-6) {
        ref = poise_v3(0, 1, 0);
        e0 = poise_v3_madd(ref, d, -poise_v3_dot(ref, d));
    }
    e0 = poise_v3_normalize(e0);
    poise_vec3 e1 = poise_v3_cross(e0, d);
    poise_vec3 n = poise_v3_add(poise_v3_scale(e0, cos(around)), poise_v3_scale(e1, sin(around)));
    poise_vec3 centre = poise_v3_madd(poise_v3_madd(c->a, axis, along), n, c->radius + standoff);
    /* Tag frame columns: z = -n (into the surface), y = d, x = y cross z; then roll about
     * the tag's z. */
    poise_vec3 z = poise_v3_scale(n, -1.0), y = d, x = poise_v3_cross(y, z);
    double cr = cos(roll), sr = sin(roll);
    poise_vec3 xr = poise_v3_add(poise_v3_scale(x, cr), poise_v3_scale(y, sr));
    poise_vec3 yr = poise_v3_sub(poise_v3_scale(y, cr), poise_v3_scale(x, sr));
    poise_mat3 R = {{xr.x, yr.x, z.x, xr.y, yr.y, z.y, xr.z, yr.z, z.z}};
    poise_xform t = {poise_mat3_to_quat(R), centre};
    return t;
}

int capsule_mesh_build(const poise_capsule *c, int sides, capsule_mesh *m) {
    memset(m, 0, sizeof *m);
    m->joint = c->joint;
    if (sides < 6) sides = 6;
    int cap_rings = sides / 4 < 2 ? 2 : sides / 4;
    /* Rings from the pole at a (ring 0, a single point) over the hemisphere at a, the
     * cylinder, the hemisphere at b, to the pole at b. */
    int rings = 2 * cap_rings + 1; /* ring indices 1..rings-1 are circles */
    int nv = 2 + (rings - 1) * sides;
    int nt = 2 * sides * (rings - 1);
    m->pos = malloc(sizeof *m->pos * nv);
    m->normal = malloc(sizeof *m->normal * nv);
    m->tri = malloc(sizeof *m->tri * nt);
    if (!m->pos || !m->normal || !m->tri) {
        capsule_mesh_free(m);
        return -1;
    }
    poise_vec3 axis = poise_v3_sub(c->b, c->a);
    poise_vec3 d = poise_v3_norm(axis) > 1e-12 ? poise_v3_normalize(axis) : poise_v3(0, -1, 0);
    poise_vec3 ref = fabs(d.z) < 0.9 ? poise_v3(0, 0, 1) : poise_v3(0, 1, 0);
    poise_vec3 e0 = poise_v3_normalize(poise_v3_madd(ref, d, -poise_v3_dot(ref, d)));
    poise_vec3 e1 = poise_v3_cross(d, e0); /* (e0, e1, d) right-handed */
    int k = 0;
    m->pos[k] = poise_v3_madd(c->a, d, -c->radius);
    m->normal[k++] = poise_v3_scale(d, -1);
    for (int r = 1; r < rings; r++) {
        /* polar angle from -d: 0 .. pi, the cylinder between the two caps */
        double phi;
        poise_vec3 centre;
        if (r <= cap_rings) {
            phi = 0.5 * POISE_PI * r / cap_rings, centre = c->a;
        } else {
            phi = 0.5 * POISE_PI + 0.5 * POISE_PI * (r - cap_rings - 1) / cap_rings;
            centre = c->b;
        }
        for (int s = 0; s < sides; s++) {
            double th = 2 * POISE_PI * s / sides;
            poise_vec3 radial =
                poise_v3_add(poise_v3_scale(e0, cos(th)), poise_v3_scale(e1, sin(th)));
            poise_vec3 nrm =
                poise_v3_add(poise_v3_scale(radial, sin(phi)), poise_v3_scale(d, -cos(phi)));
            m->normal[k] = nrm;
            m->pos[k++] = poise_v3_madd(centre, nrm, c->radius);
        }
    }
    m->pos[k] = poise_v3_madd(c->b, d, c->radius);
    m->normal[k++] = d;
    int t = 0;
    /* Winding: th increases counter-clockwise about +d, so (ring r at s, ring r at s+1,
     * ring r+1 at s+1) has (p1 - p0) x (p2 - p0) along the outward radial direction;
     * the pole fans follow the same pattern (tested in test_render.c). */
    for (int s = 0; s < sides; s++) {
        int s1 = (s + 1) % sides;
        int v0 = 1 + s, v1 = 1 + s1;
        m->tri[t][0] = 0, m->tri[t][1] = v1, m->tri[t][2] = v0, t++;
    }
    for (int r = 1; r < rings - 1; r++) {
        int base = 1 + (r - 1) * sides, next = base + sides;
        for (int s = 0; s < sides; s++) {
            int s1 = (s + 1) % sides;
            m->tri[t][0] = base + s, m->tri[t][1] = base + s1, m->tri[t][2] = next + s1, t++;
            m->tri[t][0] = base + s, m->tri[t][1] = next + s1, m->tri[t][2] = next + s, t++;
        }
    }
    int last = 1 + (rings - 2) * sides, pole = nv - 1;
    for (int s = 0; s < sides; s++) {
        int s1 = (s + 1) % sides;
        m->tri[t][0] = last + s, m->tri[t][1] = last + s1, m->tri[t][2] = pole, t++;
    }
    m->nverts = k, m->ntris = t;
    return 0;
}

void capsule_mesh_free(capsule_mesh *m) {
    free(m->pos), free(m->normal), free(m->tri);
    memset(m, 0, sizeof *m);
}
