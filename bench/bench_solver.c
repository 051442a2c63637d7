/* Shape-solver benchmark: microseconds per solve (median, p99) and optimizer
 * iterations for the cases of issue 3. Prints a table; not a test.
 *
 *   bench_solver [N]   N solves per random row (default 2000)
 *
 * Rows (cold start unless noted, 1.75 m body, deterministic random draws):
 *   no target          random low-level parameters (classes, amplitudes, knees,
 *                      pelvis, balance point inside the feet), no wrist target
 *   one wrist          neutral shape, one right-wrist target drawn in front of
 *                      the body (x -0.6..0.2, y 0.8..1.6, z 0.25..0.75 m)
 *   two wrists + gaze  both wrists (mirrored boxes) and a gaze point
 *   sets x 21          every built-in set at 21 intensities over its range,
 *                      object at 8 positions around the body
 *   sets x 21, warm    the same, warm-started along each intensity sweep
 *   sets + one wrist   the sets row with a right-wrist target 0.55 m ahead
 *   sets + wrist, warm the same, warm-started along each intensity sweep
 * Environment overrides for experiments: REL, ABS (optimizer tolerances), PAT
 * (pattern move 0/1), POWELL (Powell direction update 0/1), SH (reach_shoulder_tol), ROUNDS
 * (max_rounds), OBJ=1 (also print the mean objective). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "poise/shape_set.h"
#include "poise/shape_solver.h"

static unsigned long long rng = 0x9E3779B97F4A7C15ull;
static double urand(double lo, double hi) {
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return lo + (hi - lo) * (double)(rng >> 11) / 9007199254740992.0;
}

static double cpu_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

/* Solves and records both clocks: the result's wall time and this thread's CPU
 * time (the machine is shared, so wall-clock tails include preemption). */
#define SOLVE(r, body, p, st, res, err)                                                            \
    do {                                                                                           \
        double c0_ = cpu_us();                                                                     \
        int rc_ = poise_shape_solve(body, p, st, res, err);                                        \
        add(r, res, rc_, cpu_us() - c0_);                                                          \
    } while (0)

typedef struct row {
    double *cpu;
    double *us;
    int *it;
    int n, cap, failed, reach_total, reach_ok;
    double obj;
} row;

static void add(row *r, const poise_shape_result *res, int rc, double cpu) {
    if (r->n == r->cap) {
        r->cap = r->cap ? 2 * r->cap : 1024;
        r->cpu = realloc(r->cpu, sizeof(double) * r->cap);
        r->us = realloc(r->us, sizeof(double) * r->cap);
        r->it = realloc(r->it, sizeof(int) * r->cap);
    }
    if (rc) r->failed++;
    r->us[r->n] = res->solve_us;
    r->cpu[r->n] = cpu;
    r->it[r->n] = res->iterations;
    r->obj += res->objective;
    r->n++;
    for (int s = 0; s < 2; s++)
        if (res->reach[s].active) r->reach_total++, r->reach_ok += res->reach[s].reachable;
}

static int cmpd(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}
static int cmpi(const void *a, const void *b) {
    return *(const int *)a - *(const int *)b;
}

static void print_row(const char *name, row *r) {
    qsort(r->us, r->n, sizeof(double), cmpd);
    qsort(r->cpu, r->n, sizeof(double), cmpd);
    qsort(r->it, r->n, sizeof(int), cmpi);
    double mean = 0;
    for (int i = 0; i < r->n; i++)
        mean += r->it[i];
    mean /= r->n;
    char reach[32] = "-";
    if (r->reach_total)
        snprintf(reach, sizeof reach, "%.1f%%", 100.0 * r->reach_ok / r->reach_total);
    printf("| %-20s | %6d | %8.1f | %8.1f | %8.1f | %8.1f | %6d | %7.2f | %6d | %-7s | %4d |\n",
           name, r->n, r->cpu[r->n / 2], r->cpu[(int)(0.99 * (r->n - 1))], r->us[r->n / 2],
           r->us[(int)(0.99 * (r->n - 1))], r->it[r->n / 2], mean, r->it[r->n - 1], reach,
           r->failed);
    if (getenv("OBJ")) printf("   mean objective %.4f\n", r->obj / r->n);
    free(r->us), free(r->it), free(r->cpu);
    memset(r, 0, sizeof *r);
}

int main(int argc, char **argv) {
    int N = argc > 1 ? atoi(argv[1]) : 2000;
    poise_body body;
    poise_error err;
    poise_body_init(&body, 1.75, &err);
    poise_shape_params base;
    poise_shape_params_default(&body, &base);
    if (getenv("REL")) base.opt.rel_tol = atof(getenv("REL"));
    if (getenv("ABS")) base.opt.abs_tol = atof(getenv("ABS"));
    if (getenv("PAT")) base.opt.pattern_move = atoi(getenv("PAT"));
    if (getenv("POWELL")) base.opt.powell = atoi(getenv("POWELL"));
    if (getenv("SH")) base.reach_shoulder_tol = atof(getenv("SH"));
    if (getenv("ROUNDS")) base.max_rounds = atoi(getenv("ROUNDS"));
    poise_shape_result res;
    row r = {0};
    printf("| case                 | solves | cpu med us | cpu p99 us | wall med | wall p99 | med "
           "it | mean it | max it | reached | fail |\n");
    printf("|----------------------|--------|----------|----------|----------|----------|--------|-"
           "--------|--------|---------|------|\n");

    for (int k = 0; k < N; k++) {
        poise_shape_params p = base;
        p.torso.sagittal_class = (poise_spine_class)(int)urand(0, 5);
        p.torso.coronal_class = (poise_spine_class)(int)urand(0, 5);
        p.torso.collar_y_state = (poise_collar_state)(int)urand(0, 2);
        p.torso.collar_z_state = (poise_collar_state)(int)urand(0, 2);
        p.torso.sagittal = urand(-1.5, 1.5), p.torso.coronal = urand(-1.5, 1.5);
        p.torso.transverse = urand(-0.6, 0.6), p.torso.collar_y = urand(-0.2, 0.2);
        p.torso.collar_z = urand(-0.2, 0.2), p.torso.abdomen_x = urand(-0.2, 0.2);
        p.knee[0] = urand(0, 0.4), p.knee[1] = urand(0, 0.4);
        p.pelvis[1] = urand(-0.2, 0.2), p.pelvis[2] = urand(-0.08, 0.08);
        p.dominant = urand(0, 1) < 0.5;
        p.balance.u = urand(0.2, 0.8), p.balance.v = urand(0.1, 0.6);
        SOLVE(&r, &body, &p, NULL, &res, &err);
    }
    print_row("no target", &r);

    for (int k = 0; k < N; k++) {
        poise_shape_params p = base;
        p.reach[1].active = 1;
        p.reach[1].target = poise_v3(urand(-0.6, 0.2), urand(0.8, 1.6), urand(0.25, 0.75));
        SOLVE(&r, &body, &p, NULL, &res, &err);
    }
    print_row("one wrist", &r);

    for (int k = 0; k < N; k++) {
        poise_shape_params p = base;
        p.reach[1].active = 1;
        p.reach[1].target = poise_v3(urand(-0.6, 0.2), urand(0.8, 1.6), urand(0.25, 0.75));
        p.reach[0].active = 1;
        p.reach[0].target = poise_v3(urand(-0.2, 0.6), urand(0.8, 1.6), urand(0.25, 0.75));
        p.gaze_active = 1;
        p.gaze_point = poise_v3(urand(-1, 1), urand(0.5, 2.0), urand(0.5, 2.0));
        p.head_weight = urand(0.3, 1.0);
        SOLVE(&r, &body, &p, NULL, &res, &err);
    }
    print_row("two wrists + gaze", &r);

    for (int pass = 0; pass < 4; pass++) {
        for (int s = 0; s < poise_shape_set_builtin_count(); s++) {
            poise_shape_set set;
            poise_shape_set_builtin(poise_shape_set_builtin_name(s), &set, &err);
            for (int o = 0; o < 8; o++) {
                poise_vec3 obj = poise_v3(1.0 * sin(o * 0.785398163), 1.2, cos(o * 0.785398163));
                poise_shape_state st;
                poise_shape_state_reset(&st);
                for (int k = 0; k <= 20; k++) {
                    double i =
                        set.min_intensity + (set.max_intensity - set.min_intensity) * k / 20.0;
                    poise_shape_params q, b = base;
                    if (pass >= 2)
                        b.reach[1].active = 1, b.reach[1].target = poise_v3(-0.3, 1.15, 0.55);
                    poise_shape_vector v;
                    poise_shape_set_eval(&set, i, &obj, b.feet, &v, &err);
                    poise_shape_vector_apply(&v, &b, &q);
                    SOLVE(&r, &body, &q, pass == 1 || pass == 3 ? &st : NULL, &res, &err);
                }
            }
        }
        static const char *const names[4] = {"sets x 21", "sets x 21, warm", "sets + one wrist",
                                             "sets + wrist, warm"};
        print_row(names[pass], &r);
    }
    return 0;
}
