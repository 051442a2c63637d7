/* Balance: foot-relative target frame (round trip, corners), the direct search
 * of the root-ankle offsets through the real lower body + full-body COM
 * (convergence, evaluation counts cold and warm, the last-callback guarantee,
 * an unreachable target), and the feedback controller over a sequence. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdlib.h>
#include <time.h>

#include "check.h"
#include "poise/balance.h"
#include "poise/lower_body.h"

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}
static double srand1(unsigned *s) {
    return 2.0 * urand(s) - 1.0;
}

/* The solver's job, in miniature: a full pose whose lower body comes from the
 * IK with the given root-ankle offsets, upper body fixed (arms held forward so
 * the COM is not trivially over the pelvis). */
typedef struct ctx {
    const poise_body *body;
    poise_lb_input in;
    poise_pose pose;
    double last[2];
    int calls;
} ctx;

static int com_of(void *user, const double off[2], poise_vec2 *com_xz, poise_error *err) {
    (void)err;
    ctx *c = user;
    c->in.ankle_offset_x = off[0];
    c->in.ankle_offset_z = off[1];
    poise_lower_body_solve(c->body, &c->in, NULL, &c->pose, NULL);
    poise_fk fk;
    poise_fk_compute(c->body, &c->pose, &fk);
    poise_vec3 com = poise_body_com(c->body, &fk);
    com_xz->x = com.x, com_xz->y = com.z;
    c->last[0] = off[0], c->last[1] = off[1];
    c->calls++;
    return 0;
}

static void setup(ctx *c, const poise_body *b, unsigned *seed) {
    c->body = b;
    poise_pose_rest(b, &c->pose);
    poise_lower_body_feet(b, &c->pose, c->in.foot);
    double width = 0.1 + 0.3 * urand(seed), ahead = 0.25 * srand1(seed);
    c->in.foot[POISE_LEFT].pos.x = 0.5 * width, c->in.foot[POISE_RIGHT].pos.x = -0.5 * width;
    c->in.foot[POISE_LEFT].pos.z = ahead;
    for (int s = 0; s < 2; s++) {
        c->in.foot[s].rot = poise_quat_about(1, 0.3 * srand1(seed));
        c->in.knee[s] = 0.4 * urand(seed);
    }
    c->in.root = urand(seed) < 0.5 ? POISE_LEFT : POISE_RIGHT;
    c->in.ankle_offset_x = c->in.ankle_offset_z = 0;
    c->in.pelvis_x = 0.1 * srand1(seed), c->in.pelvis_y = 0.1 * srand1(seed), c->in.pelvis_z = 0;
    c->pose.angle[POISE_DOF_SHOULDER_L_X - 6] = -0.8 * urand(seed);
    c->pose.angle[POISE_DOF_SHOULDER_R_X - 6] = -0.8 * urand(seed);
    c->pose.angle[POISE_DOF_CHEST_X - 6] = 0.3 * srand1(seed);
    c->calls = 0;
}

static void test_frame(const poise_body *b) {
    unsigned seed = 3;
    ctx c;
    setup(&c, b, &seed);
    int root = c.in.root, fs = 1 - root;
    poise_fk fk;
    poise_pose p = c.pose;
    poise_lower_body_solve(b, &c.in, NULL, &p, NULL);
    poise_fk_compute(b, &p, &fk);
    poise_vec2 rh = poise_balance_point(b, c.in.foot, root, 0, 0);
    poise_vec2 ft = poise_balance_point(b, c.in.foot, root, 1, 1);
    CHECK(fabs(rh.x - fk.monitor[root][POISE_MON_HEEL].x) < 1e-12 &&
              fabs(rh.y - fk.monitor[root][POISE_MON_HEEL].z) < 1e-12,
          "(0, 0) is the root heel");
    CHECK(fabs(ft.x - fk.monitor[fs][POISE_MON_TOE].x) < 1e-12 &&
              fabs(ft.y - fk.monitor[fs][POISE_MON_TOE].z) < 1e-12,
          "(1, 1) is the free toe");
    double worst = 0;
    for (int i = 0; i < 200; i++) {
        double u = 1.6 * urand(&seed) - 0.3, v = 1.6 * urand(&seed) - 0.3, u2, v2;
        poise_vec2 q = poise_balance_point(b, c.in.foot, root, u, v);
        CHECK(poise_balance_uv(b, c.in.foot, root, q, &u2, &v2) == 0, "uv inverse");
        worst = fmax(worst, fmax(fabs(u - u2), fabs(v - v2)));
    }
    CHECK(worst < 1e-10, "uv -> point -> uv round trip: %.3g", worst);
    poise_balance_target t = {POISE_BALANCE_FEET, 0.5, 0.3, {0.01, -0.02}};
    poise_vec2 tp = poise_balance_target_point(b, c.in.foot, root, &t);
    poise_vec2 base = poise_balance_point(b, c.in.foot, root, 0.5, 0.3);
    CHECK(fabs(tp.x - base.x - 0.01) < 1e-15 && fabs(tp.y - base.y + 0.02) < 1e-15,
          "FEET mode adds the world offset");
    int contact[2] = {1, 1};
    CHECK(poise_balance_support_distance(b, c.in.foot, contact, base) < 0, "(0.5, 0.3) inside");
    check_note("foot-relative frame: corners are heels/toes, round trip within %.2g", worst);
}

static void test_search(const poise_body *b) {
    unsigned seed = 2024;
    poise_balance_options opt;
    poise_balance_options_default(&opt);
    int n = 300, ok = 0, inside = 0, cold_evals = 0, cold_max = 0, warm_evals = 0, warm_max = 0;
    double worst = 0;
    int last_ok = 1;
    for (int i = 0; i < n; i++) {
        ctx c;
        setup(&c, b, &seed);
        /* From the root foot to a little past the middle: shifting the COM over
         * the free foot itself takes more than the root ankle (the free knee is
         * held exact), see test_far_side. */
        poise_balance_target t = {
            POISE_BALANCE_FEET, 0.15 + 0.45 * urand(&seed), 0.15 + 0.5 * urand(&seed), {0, 0}};
        poise_vec2 target = poise_balance_target_point(b, c.in.foot, c.in.root, &t);
        int contact[2] = {1, 1};
        inside += poise_balance_support_distance(b, c.in.foot, contact, target) < 0;
        poise_balance_state st;
        poise_balance_state_reset(&st);
        poise_balance_result r;
        poise_error err;
        int rc = poise_balance_search(&opt, target, com_of, &c, &st, &r, &err);
        CHECK(rc == 0, "search %d: %s", i, err.message);
        ok += rc == 0 && r.converged;
        worst = fmax(worst, r.error);
        cold_evals += r.evals;
        cold_max = r.evals > cold_max ? r.evals : cold_max;
        CHECK(r.evals == c.calls, "evals reported = callbacks made");
        last_ok &= c.last[0] == st.offset[0] && c.last[1] == st.offset[1];
        /* Independent check of the answer at the returned offsets. */
        poise_vec2 com;
        com_of(&c, st.offset, &com, NULL);
        CHECK(hypot(com.x - target.x, com.y - target.y) <= 1e-4, "COM on target (search %d)", i);
        /* Warm start: a target 5 mm away, reusing offsets and Jacobian (what a
         * solver does between optimizer evaluations or frames). */
        poise_vec2 t2 = {target.x + 0.005 * srand1(&seed), target.y + 0.005 * srand1(&seed)};
        c.calls = 0;
        rc = poise_balance_search(&opt, t2, com_of, &c, &st, &r, &err);
        CHECK(rc == 0 && r.error <= opt.tol, "warm search %d: %s", i, rc ? err.message : "");
        warm_evals += r.evals;
        warm_max = r.evals > warm_max ? r.evals : warm_max;
        worst = fmax(worst, r.error);
    }
    CHECK(ok == n, "all %d searches converged (%d)", n, ok);
    CHECK(worst <= 1e-6, "COM error <= 1e-6 m: worst %.3g", worst);
    CHECK(last_ok, "the last callback is always at the returned offsets");
    check_note("direct search, %d random stances and targets (%d inside the support polygon), "
               "tol 1e-6 m: worst error %.2g m; cold start %.2f evaluations on average (max %d), "
               "warm start (5 mm move, Jacobian kept) %.2f (max %d)",
               n, inside, worst, (double)cold_evals / n, cold_max, (double)warm_evals / n,
               warm_max);

    /* Unreachable: 1 m in front of the toes. Fails cleanly, closest kept. */
    ctx c;
    setup(&c, b, &seed);
    poise_vec2 far = poise_balance_point(b, c.in.foot, c.in.root, 0.5, 8.0);
    poise_balance_state st;
    poise_balance_state_reset(&st);
    poise_balance_result r;
    poise_error err;
    int rc = poise_balance_search(&opt, far, com_of, &c, &st, &r, &err);
    CHECK(rc != 0 && !r.converged && r.at_bound, "far target reported (rc %d, at_bound %d)", rc,
          r.at_bound);
    CHECK(r.evals <= opt.max_evals + 1, "budget kept: %d", r.evals);
    CHECK(c.last[0] == st.offset[0] && c.last[1] == st.offset[1],
          "closest pose was evaluated last");
    int contact[2] = {1, 1};
    CHECK(poise_balance_support_distance(b, c.in.foot, contact, far) > 0, "far target outside");
    check_note("target 1 m past the toes: \"%s\" (closest COM %.3f m away)", err.message, r.error);

    /* Over the free foot (u = 0.95) in a wide stance: inside the support
     * polygon but out of reach of the root ankle with both knees held; the
     * search returns the closest COM it found and says so. */
    setup(&c, b, &seed);
    c.in.foot[POISE_LEFT].pos.x = 0.2, c.in.foot[POISE_RIGHT].pos.x = -0.2;
    poise_vec2 side = poise_balance_point(b, c.in.foot, c.in.root, 0.95, 0.3);
    poise_balance_state_reset(&st);
    rc = poise_balance_search(&opt, side, com_of, &c, &st, &r, &err);
    check_note("target over the free foot of a 0.4 m stance (inside the polygon: %d): rc %d, "
               "closest COM %.3f m away, %d evaluations",
               poise_balance_support_distance(b, c.in.foot, contact, side) < 0, rc, r.error,
               r.evals);
    CHECK(c.last[0] == st.offset[0] && c.last[1] == st.offset[1], "closest pose evaluated last");
}

static void test_controller(const poise_body *b) {
    unsigned seed = 8;
    ctx c;
    setup(&c, b, &seed);
    int frames = 120;
    poise_balance_controller ctrl;
    double h = 0.95 - c.in.foot[c.in.root].pos.y;
    poise_balance_controller_init(&ctrl, &c.in.foot[c.in.root], h);
    /* Target: holds at A for 20 frames, moves to B over 30 frames, holds. */
    poise_vec2 A = poise_balance_point(b, c.in.foot, c.in.root, 0.4, 0.3);
    poise_vec2 B = poise_balance_point(b, c.in.foot, c.in.root, 0.7, 0.55);
    double off[2] = {0, 0}, err_at_20 = 0, err_end = 0, err_moving = 0;
    int settled = -1;
    for (int f = 0; f < frames; f++) {
        double s = f < 20 ? 0 : f < 50 ? (f - 20) / 30.0 : 1;
        poise_vec2 t = {A.x + s * (B.x - A.x), A.y + s * (B.y - A.y)};
        poise_vec2 com;
        com_of(&c, off, &com, NULL); /* this frame's pose with the current offsets */
        double e = hypot(com.x - t.x, com.y - t.y);
        if (f == 19) err_at_20 = e;
        if (f >= 20 && f < 50) err_moving = fmax(err_moving, e);
        if (f >= 50 && e <= 1e-4 && settled < 0) settled = f;
        if (f >= 50 && e > 1e-4) settled = -1;
        err_end = e;
        poise_balance_controller_step(&ctrl, t, com, off);
    }
    CHECK(err_at_20 < 1e-4, "controller converges on a still target in 20 frames: %.3g m",
          err_at_20);
    CHECK(err_end < 1e-6, "controller lands on the final target: %.3g m", err_end);
    CHECK(settled >= 50, "settles after the target stops");
    check_note("feedback controller (gain %.2f): error %.2g m after 20 frames on a still target; "
               "largest lag %.1f mm while the target moves 6 cm/s-ish over 30 frames; within 1e-4 "
               "m from frame %d (target still from frame 50); %.2g m at frame %d",
               ctrl.gain, err_at_20, err_moving * 1e3, settled, err_end, frames);
}

static void bench(const poise_body *b) {
    unsigned seed = 11;
    ctx c;
    setup(&c, b, &seed);
    poise_balance_options opt;
    poise_balance_options_default(&opt);
    poise_vec2 t = poise_balance_point(b, c.in.foot, c.in.root, 0.5, 0.35);
    poise_balance_state st;
    poise_balance_state_reset(&st);
    poise_balance_search(&opt, t, com_of, &c, &st, NULL, NULL);
    int reps = 2000, evals = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < reps; i++) {
        poise_vec2 ti = {t.x + 0.002 * ((i % 7) - 3), t.y + 0.002 * ((i % 5) - 2)};
        poise_balance_result r;
        poise_balance_search(&opt, ti, com_of, &c, &st, &r, NULL);
        evals += r.evals;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / reps;
    check_note("warm search with lower body + FK + COM callback: %.0f ns per search, %.2f "
               "evaluations per search",
               ns, (double)evals / reps);
}

int main(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    test_frame(&b);
    test_search(&b);
    test_controller(&b);
    bench(&b);
    return check_done();
}
