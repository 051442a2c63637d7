#define _POSIX_C_SOURCE 200809L
#include "fit_util.h"

#include <math.h>
#include <pthread.h>
#include <unistd.h>
#include <stdlib.h>
#include <time.h>

double fit_now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double fit_median(double *v, size_t n) {
    if (n == 0) return NAN;
    qsort(v, n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct worker {
    int (*fn)(void *ctx, int i);
    void *ctx;
    int first, step, n;
    int rc;
} worker;

static void *run_worker(void *arg) {
    worker *w = arg;
    for (int i = w->first; i < w->n && !w->rc; i += w->step)
        w->rc = w->fn(w->ctx, i);
    return NULL;
}

int fit_cores(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n >= 1 ? (int)n : 1;
}

int fit_parallel_for(int n, int threads, int (*fn)(void *ctx, int i), void *ctx) {
    if (threads < 1) threads = 1;
    if (threads > n) threads = n > 0 ? n : 1;
    if (threads > 64) threads = 64;
    worker w[64];
    pthread_t tid[64];
    int started[64] = {0};
    for (int t = 0; t < threads; t++)
        w[t] = (worker){fn, ctx, t, threads, n, 0};
    for (int t = 1; t < threads; t++)
        started[t] = pthread_create(&tid[t], NULL, run_worker, &w[t]) == 0;
    /* Work of a thread that could not start runs here. */
    run_worker(&w[0]);
    for (int t = 1; t < threads; t++)
        if (!started[t]) run_worker(&w[t]);
    int rc = w[0].rc;
    for (int t = 1; t < threads; t++) {
        if (started[t]) pthread_join(tid[t], NULL);
        if (!rc) rc = w[t].rc;
    }
    return rc;
}
