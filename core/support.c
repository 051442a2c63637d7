/* Centre of mass (Dempster/Winter segments) and the support polygon (paper
 * section 4: convex hull of the monitor points of the feet in contact). */
#include <float.h>
#include <math.h>
#include <string.h>

#include "poise/body.h"

poise_vec3 poise_body_com(const poise_body *b, const poise_fk *fk) {
    poise_vec3 c = {0, 0, 0};
    double m = 0;
    for (int s = 0; s < POISE_SEGMENT_COUNT; s++) {
        poise_vec3 p = poise_xform_apply(fk->joint[b->seg_joint[s]], b->seg_com[s]);
        c = poise_v3_madd(c, p, b->seg_mass[s]);
        m += b->seg_mass[s];
    }
    return poise_v3_scale(c, 1.0 / m);
}

void poise_body_com_jacobian(const poise_body *b, const poise_pose *pose, const poise_fk *fk,
                             double *J) {
    double Js[3 * POISE_DOF_COUNT];
    double m = 0;
    memset(J, 0, sizeof Js);
    for (int s = 0; s < POISE_SEGMENT_COUNT; s++)
        m += b->seg_mass[s];
    for (int s = 0; s < POISE_SEGMENT_COUNT; s++) {
        poise_vec3 p = poise_xform_apply(fk->joint[b->seg_joint[s]], b->seg_com[s]);
        poise_fk_jacobian(b, pose, fk, b->seg_joint[s], p, Js);
        double w = b->seg_mass[s] / m;
        for (int i = 0; i < 3 * POISE_DOF_COUNT; i++)
            J[i] += w * Js[i];
    }
}

static double cross2(poise_vec2 o, poise_vec2 a, poise_vec2 b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

/* Andrew's monotone chain; n is small (<= 8), so insertion sort. */
int poise_convex_hull(const poise_vec2 *in, int n, poise_vec2 *hull) {
    poise_vec2 p[64];
    if (n > 64) n = 64;
    memcpy(p, in, sizeof(poise_vec2) * n);
    for (int i = 1; i < n; i++)
        for (int j = i;
             j > 0 && (p[j].x < p[j - 1].x || (p[j].x == p[j - 1].x && p[j].y < p[j - 1].y)); j--) {
            poise_vec2 t = p[j];
            p[j] = p[j - 1], p[j - 1] = t;
        }
    if (n < 3) {
        memcpy(hull, p, sizeof(poise_vec2) * n);
        return n;
    }
    poise_vec2 h[130];
    int k = 0;
    for (int i = 0; i < n; i++) {
        while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0)
            k--;
        h[k++] = p[i];
    }
    for (int i = n - 2, t = k + 1; i >= 0; i--) {
        while (k >= t && cross2(h[k - 2], h[k - 1], p[i]) <= 0)
            k--;
        h[k++] = p[i];
    }
    k--; /* the last point repeats the first */
    memcpy(hull, h, sizeof(poise_vec2) * k);
    return k;
}

int poise_support_polygon(const poise_fk *fk, const int in_contact[2], poise_vec2 hull[8]) {
    poise_vec2 pts[2 * POISE_MON_PER_FOOT];
    int n = 0;
    for (int s = 0; s < 2; s++) {
        if (!in_contact[s]) continue;
        for (int m = 0; m < POISE_MON_PER_FOOT; m++) {
            pts[n].x = fk->monitor[s][m].x;
            pts[n].y = fk->monitor[s][m].z;
            n++;
        }
    }
    return n ? poise_convex_hull(pts, n, hull) : 0;
}

static double seg_dist(poise_vec2 p, poise_vec2 a, poise_vec2 b) {
    double dx = b.x - a.x, dy = b.y - a.y, L2 = dx * dx + dy * dy;
    double t = L2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / L2 : 0;
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    double ex = a.x + t * dx - p.x, ey = a.y + t * dy - p.y;
    return sqrt(ex * ex + ey * ey);
}

double poise_polygon_signed_distance(const poise_vec2 *poly, int n, poise_vec2 p) {
    if (n <= 0) return INFINITY;
    if (n == 1) return seg_dist(p, poly[0], poly[0]);
    double d = DBL_MAX;
    int inside = n >= 3;
    for (int i = 0; i < n; i++) {
        poise_vec2 a = poly[i], b = poly[(i + 1) % n];
        double di = seg_dist(p, a, b);
        if (di < d) d = di;
        if (n >= 3 && cross2(a, b, p) < 0) inside = 0;
    }
    return inside ? -d : d;
}
