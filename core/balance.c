/* Balance (paper section 4): foot-relative targets, support polygon, the direct
 * search of the root-ankle offsets and the feedback controller. See
 * poise/balance.h. */
#include "poise/balance.h"

#include <math.h>

static poise_vec2 floor_point(const poise_xform *foot, poise_vec3 local) {
    poise_vec3 p = poise_xform_apply(*foot, local);
    poise_vec2 q = {p.x, p.z};
    return q;
}

/* Heel and toe floor points of the root (index 0) and free (1) foot. */
static void heel_toe(const poise_body *b, const poise_xform foot[2], int root, poise_vec2 heel[2],
                     poise_vec2 toe[2]) {
    int rs = root == POISE_RIGHT ? POISE_RIGHT : POISE_LEFT;
    for (int i = 0; i < 2; i++) {
        int s = i == 0 ? rs : 1 - rs;
        heel[i] = floor_point(&foot[s], b->monitor[s][POISE_MON_HEEL]);
        toe[i] = floor_point(&foot[s], b->monitor[s][POISE_MON_TOE]);
    }
}

static poise_vec2 bilinear(const poise_vec2 h[2], const poise_vec2 t[2], double u, double v) {
    poise_vec2 r0 = {h[0].x + v * (t[0].x - h[0].x), h[0].y + v * (t[0].y - h[0].y)};
    poise_vec2 r1 = {h[1].x + v * (t[1].x - h[1].x), h[1].y + v * (t[1].y - h[1].y)};
    poise_vec2 p = {r0.x + u * (r1.x - r0.x), r0.y + u * (r1.y - r0.y)};
    return p;
}

poise_vec2 poise_balance_point(const poise_body *b, const poise_xform foot[2], int root, double u,
                               double v) {
    poise_vec2 h[2], t[2];
    heel_toe(b, foot, root, h, t);
    return bilinear(h, t, u, v);
}

int poise_balance_uv(const poise_body *b, const poise_xform foot[2], int root, poise_vec2 point,
                     double *u_out, double *v_out) {
    poise_vec2 h[2], t[2];
    heel_toe(b, foot, root, h, t);
    double u = 0.5, v = 0.5;
    *u_out = 0, *v_out = 0;
    for (int it = 0; it < 30; it++) {
        poise_vec2 p = bilinear(h, t, u, v);
        double rx = point.x - p.x, rz = point.y - p.y;
        /* dP/du and dP/dv */
        double ux = (h[1].x - h[0].x) + v * ((t[1].x - h[1].x) - (t[0].x - h[0].x));
        double uz = (h[1].y - h[0].y) + v * ((t[1].y - h[1].y) - (t[0].y - h[0].y));
        double vx = (1 - u) * (t[0].x - h[0].x) + u * (t[1].x - h[1].x);
        double vz = (1 - u) * (t[0].y - h[0].y) + u * (t[1].y - h[1].y);
        double det = ux * vz - uz * vx;
        if (fabs(det) < 1e-14) return -1;
        double du = (rx * vz - rz * vx) / det, dv = (ux * rz - uz * rx) / det;
        u += du, v += dv;
        if (fabs(du) + fabs(dv) < 1e-15) break;
    }
    *u_out = u, *v_out = v;
    return 0;
}

poise_vec2 poise_balance_target_point(const poise_body *b, const poise_xform foot[2], int root,
                                      const poise_balance_target *target) {
    if (target->mode == POISE_BALANCE_WORLD) return target->offset;
    poise_vec2 p = poise_balance_point(b, foot, root, target->u, target->v);
    p.x += target->offset.x, p.y += target->offset.y;
    return p;
}

int poise_balance_support(const poise_body *b, const poise_xform foot[2], const int in_contact[2],
                          poise_vec2 hull[8]) {
    poise_vec2 pts[2 * POISE_MON_PER_FOOT];
    int n = 0;
    for (int s = 0; s < 2; s++) {
        if (!in_contact[s]) continue;
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            pts[n++] = floor_point(&foot[s], b->monitor[s][m]);
    }
    return n ? poise_convex_hull(pts, n, hull) : 0;
}

double poise_balance_support_distance(const poise_body *b, const poise_xform foot[2],
                                      const int in_contact[2], poise_vec2 point) {
    poise_vec2 hull[8];
    int n = poise_balance_support(b, foot, in_contact, hull);
    return n ? poise_polygon_signed_distance(hull, n, point) : INFINITY;
}

/* ---- direct search ---- */

void poise_balance_options_default(poise_balance_options *opt) {
    opt->tol = 1e-6;
    opt->max_evals = 24;
    opt->fd_step = 1e-4;
    opt->max_step = 0.25;
    opt->lo[0] = opt->lo[1] = -0.6;
    opt->hi[0] = opt->hi[1] = 0.6;
}

void poise_balance_state_reset(poise_balance_state *s) {
    s->offset[0] = s->offset[1] = 0;
    for (int i = 0; i < 4; i++)
        s->J[i] = 0;
    s->J_valid = 0;
}

static double clampd(double x, double lo, double hi) {
    return x < lo ? lo : x > hi ? hi : x;
}

typedef struct search {
    const poise_balance_options *opt;
    poise_vec2 target;
    poise_balance_com_fn fn;
    void *user;
    poise_error *err;
    int evals;
    double last[2]; /* offsets of the most recent callback */
} search;

/* Residual COM - target at offsets x; returns non-zero if the callback failed. */
static int eval(search *s, const double x[2], double f[2], poise_vec2 *com) {
    s->evals++;
    s->last[0] = x[0], s->last[1] = x[1];
    if (s->fn(s->user, x, com, s->err)) return -1;
    f[0] = com->x - s->target.x, f[1] = com->y - s->target.y;
    return 0;
}

static int fd_jacobian(search *s, const double x[2], const double f[2], double J[4]) {
    for (int i = 0; i < 2; i++) {
        double h = s->opt->fd_step, xi[2] = {x[0], x[1]}, fi[2];
        if (x[i] + h > s->opt->hi[i]) h = -h; /* stay inside the bounds */
        xi[i] += h;
        poise_vec2 com;
        if (eval(s, xi, fi, &com)) return -1;
        J[i] = (fi[0] - f[0]) / h;     /* d com_x / d x_i */
        J[2 + i] = (fi[1] - f[1]) / h; /* d com_z / d x_i */
    }
    return 0;
}

int poise_balance_search(const poise_balance_options *opt_in, poise_vec2 target,
                         poise_balance_com_fn com_fn, void *user, poise_balance_state *st,
                         poise_balance_result *res, poise_error *err) {
    poise_balance_options defaults;
    const poise_balance_options *opt = opt_in;
    if (!opt) {
        poise_balance_options_default(&defaults);
        opt = &defaults;
    }
    search s = {opt, target, com_fn, user, err, 0, {0, 0}};
    poise_balance_result r = {0};
    double x[2], f[2] = {0, 0};
    poise_vec2 com = {0, 0};
    for (int i = 0; i < 2; i++)
        x[i] = clampd(isfinite(st->offset[i]) ? st->offset[i] : 0.0, opt->lo[i], opt->hi[i]);
    int failed = eval(&s, x, f, &com);
    double fn = hypot(f[0], f[1]);
    /* Newton steps, damped Levenberg-Marquardt style when a step fails: the
     * damping turns the step toward steepest descent and shortens it, which
     * also finds the closest point when the target is out of reach. */
    double lambda = 0;
    int fails = 0, fresh = 0;
    while (!failed && fn > opt->tol && s.evals < opt->max_evals) {
        if (!st->J_valid) {
            if ((failed = fd_jacobian(&s, x, f, st->J))) break;
            st->J_valid = 1;
            fresh = 1;
            if (s.evals >= opt->max_evals) break;
        }
        const double *J = st->J;
        /* (J^T J + lambda I) dx = -J^T f */
        double a = J[0] * J[0] + J[2] * J[2] + lambda, bb = J[0] * J[1] + J[2] * J[3];
        double d = J[1] * J[1] + J[3] * J[3] + lambda;
        double g0 = J[0] * f[0] + J[2] * f[1], g1 = J[1] * f[0] + J[3] * f[1];
        double det = a * d - bb * bb;
        if (!(det > 1e-18 * (a + d) * (a + d))) {
            if (fresh && lambda > 0) break; /* nothing left to try */
            if (fresh) {
                lambda = 1e-2 * (a + d);
                continue;
            }
            st->J_valid = 0; /* start afresh from differences */
            continue;
        }
        double dx[2] = {-(d * g0 - bb * g1) / det, -(-bb * g0 + a * g1) / det};
        double len = hypot(dx[0], dx[1]);
        if (len > opt->max_step) dx[0] *= opt->max_step / len, dx[1] *= opt->max_step / len;
        double xn[2], fnew[2];
        poise_vec2 comn;
        for (int i = 0; i < 2; i++)
            xn[i] = clampd(x[i] + dx[i], opt->lo[i], opt->hi[i]);
        double sx[2] = {xn[0] - x[0], xn[1] - x[1]};
        double ss = sx[0] * sx[0] + sx[1] * sx[1];
        if (ss < 1e-28) break; /* pinned at a bound, or no move left */
        if ((failed = eval(&s, xn, fnew, &comn))) break;
        r.iterations++;
        /* Broyden's update with the step actually taken. */
        double y[2] = {fnew[0] - f[0], fnew[1] - f[1]};
        double q0 = y[0] - (J[0] * sx[0] + J[1] * sx[1]);
        double q1 = y[1] - (J[2] * sx[0] + J[3] * sx[1]);
        st->J[0] += q0 * sx[0] / ss, st->J[1] += q0 * sx[1] / ss;
        st->J[2] += q1 * sx[0] / ss, st->J[3] += q1 * sx[1] / ss;
        double fnn = hypot(fnew[0], fnew[1]);
        if (fnn < fn) {
            x[0] = xn[0], x[1] = xn[1], f[0] = fnew[0], f[1] = fnew[1], com = comn, fn = fnn;
            lambda *= 0.25;
            fails = 0;
            fresh = 0;
        } else {
            if (++fails >= 8) break;
            if (fails == 2 && !fresh) {
                st->J_valid = 0; /* Broyden lost its way: rebuild at the best point */
            } else {
                double tr = J[0] * J[0] + J[1] * J[1] + J[2] * J[2] + J[3] * J[3];
                lambda = lambda > 0 ? 4.0 * lambda : 1e-2 * tr;
            }
        }
    }
    st->offset[0] = x[0], st->offset[1] = x[1];
    /* The caller's last evaluated pose must be the answer. */
    if (!failed && (s.last[0] != x[0] || s.last[1] != x[1])) failed = eval(&s, x, f, &com);
    r.evals = s.evals;
    r.error = hypot(f[0], f[1]);
    r.com = com;
    r.converged = !failed && r.error <= opt->tol;
    for (int i = 0; i < 2; i++)
        r.at_bound |= x[i] <= opt->lo[i] || x[i] >= opt->hi[i];
    if (res) *res = r;
    if (failed) return poise_error_prefix(err, "balance search");
    if (!r.converged)
        return poise_error_set(err,
                               "balance: COM target (%.4f, %.4f) not reached: %.3g m off after %d "
                               "evaluations%s",
                               target.x, target.y, r.error, r.evals,
                               r.at_bound ? " (ankle offsets at their bounds)" : "");
    return 0;
}

/* ---- feedback controller ---- */

void poise_balance_controller_init(poise_balance_controller *c, const poise_xform *root_foot,
                                   double h) {
    poise_vec3 fx = poise_quat_rotate(root_foot->rot, poise_v3(1, 0, 0));
    poise_vec3 fz = poise_quat_rotate(root_foot->rot, poise_v3(0, 0, 1));
    c->gain = 0.5;
    c->J[0] = -h * fz.x, c->J[1] = h * fx.x;
    c->J[2] = -h * fz.z, c->J[3] = h * fx.z;
    c->offset[0] = c->offset[1] = 0;
    c->lo[0] = c->lo[1] = -0.6;
    c->hi[0] = c->hi[1] = 0.6;
}

void poise_balance_controller_step(poise_balance_controller *c, poise_vec2 target, poise_vec2 com,
                                   double out[2]) {
    /* The paper's feedback: world X error drives the ankle Z, Z error the ankle
     * X; the Jacobian's inverse does that mapping through the foot's axes. */
    double e0 = target.x - com.x, e1 = target.y - com.y;
    const double *J = c->J;
    double det = J[0] * J[3] - J[1] * J[2];
    if (fabs(det) > 1e-12) {
        double d0 = (J[3] * e0 - J[1] * e1) / det, d1 = (-J[2] * e0 + J[0] * e1) / det;
        for (int i = 0; i < 2; i++)
            c->offset[i] = clampd(c->offset[i] + c->gain * (i ? d1 : d0), c->lo[i], c->hi[i]);
    }
    out[0] = c->offset[0], out[1] = c->offset[1];
}
