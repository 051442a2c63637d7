/* Foot contact detection: height + speed thresholds with hysteresis
 * (poise/contacts.h). */
#include "poise/contacts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void poise_contact_options_default(poise_contact_options *opt) {
    opt->height_on = 0.04;
    opt->height_off = 0.07;
    opt->speed_on = 0.25;
    opt->speed_off = 0.45;
    opt->min_frames = 3;
    opt->floor_y = NAN;
}

void poise_contacts_free(poise_contacts *c) {
    if (!c) return;
    free(c->planted);
    free(c->support);
    free(c->phases);
    memset(c, 0, sizeof *c);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Fills runs of `value` shorter than min inside the per-side sequence s (stride
 * 2) with the opposite value. Runs touching the clip ends are kept for gaps
 * (value 0) so that a foot leaving at the last frames is not glued down. */
static void drop_short_runs(unsigned char *s, int n, int value, int min, int keep_ends) {
    int f = 0;
    while (f < n) {
        if (s[2 * f] != value) {
            f++;
            continue;
        }
        int g = f;
        while (g < n && s[2 * g] == value)
            g++;
        int at_end = f == 0 || g == n;
        if (g - f < min && !(keep_ends && at_end))
            for (int k = f; k < g; k++)
                s[2 * k] = (unsigned char)!value;
        f = g;
    }
}

int poise_contacts_detect(const poise_body *body, const poise_pose *poses, int n, double frame_time,
                          const poise_contact_options *opt_in, poise_contacts *out,
                          poise_error *err) {
    memset(out, 0, sizeof *out);
    if (n < 1) return poise_error_set(err, "contacts: the clip has no frames");
    if (!(frame_time > 0)) return poise_error_set(err, "contacts: frame time must be > 0");
    poise_contact_options opt;
    if (opt_in)
        opt = *opt_in;
    else
        poise_contact_options_default(&opt);

    /* Per frame and foot: lowest monitor height, monitor points (x, z). */
    double *height = malloc(sizeof(double) * (size_t)n * 2);
    poise_vec2 *pts = malloc(sizeof(poise_vec2) * (size_t)n * 2 * POISE_MON_PER_FOOT);
    double *sorted = malloc(sizeof(double) * (size_t)n);
    out->planted = calloc((size_t)n * 2, 1);
    out->support = calloc((size_t)n, 1);
    if (!height || !pts || !sorted || !out->planted || !out->support) {
        free(height), free(pts), free(sorted);
        poise_contacts_free(out);
        return poise_error_set(err, "contacts: out of memory");
    }
    out->nframes = n;
    for (int f = 0; f < n; f++) {
        poise_fk fk;
        poise_fk_compute(body, &poses[f], &fk);
        for (int s = 0; s < 2; s++) {
            double h = INFINITY;
            for (int m = 0; m < POISE_MON_PER_FOOT; m++) {
                poise_vec3 p = fk.monitor[s][m];
                h = fmin(h, p.y);
                pts[(f * 2 + s) * POISE_MON_PER_FOOT + m] = (poise_vec2){p.x, p.z};
            }
            height[f * 2 + s] = h;
        }
        sorted[f] = fmin(height[f * 2], height[f * 2 + 1]);
    }
    double floor_y = opt.floor_y;
    if (!isfinite(floor_y)) {
        qsort(sorted, (size_t)n, sizeof *sorted, cmp_double);
        floor_y = sorted[(int)floor(0.05 * (n - 1))];
    }
    out->floor_y = floor_y;

    for (int s = 0; s < 2; s++) {
        int state = 0;
        for (int f = 0; f < n; f++) {
            int a = f > 0 ? f - 1 : f, b = f < n - 1 ? f + 1 : f;
            double speed = INFINITY;
            if (b > a)
                for (int m = 0; m < POISE_MON_PER_FOOT; m++) {
                    poise_vec2 pa = pts[(a * 2 + s) * POISE_MON_PER_FOOT + m];
                    poise_vec2 pb = pts[(b * 2 + s) * POISE_MON_PER_FOOT + m];
                    speed = fmin(speed, hypot(pb.x - pa.x, pb.y - pa.y) / ((b - a) * frame_time));
                }
            else
                speed = 0; /* a single frame: no motion */
            double h = height[f * 2 + s] - floor_y;
            if (state)
                state = !(h > opt.height_off || speed > opt.speed_off);
            else
                state = h <= opt.height_on && speed <= opt.speed_on;
            out->planted[f * 2 + s] = (unsigned char)state;
        }
        if (opt.min_frames > 1) {
            drop_short_runs(out->planted + s, n, 0, opt.min_frames, 1); /* fill gaps */
            drop_short_runs(out->planted + s, n, 1, opt.min_frames, 0); /* drop blips */
        }
    }
    free(height), free(pts), free(sorted);

    /* Phases. */
    int cap = 16;
    out->phases = malloc(sizeof *out->phases * (size_t)cap);
    if (!out->phases) {
        poise_contacts_free(out);
        return poise_error_set(err, "contacts: out of memory");
    }
    int start[2] = {-1, -1};
    for (int f = 0; f <= n; f++)
        for (int s = 0; s < 2; s++) {
            int on = f < n && out->planted[f * 2 + s];
            if (on && start[s] < 0) start[s] = f;
            if (!on && start[s] >= 0) {
                if (out->nphases == cap) {
                    cap *= 2;
                    poise_contact_phase *p = realloc(out->phases, sizeof *p * (size_t)cap);
                    if (!p) {
                        poise_contacts_free(out);
                        return poise_error_set(err, "contacts: out of memory");
                    }
                    out->phases = p;
                }
                out->phases[out->nphases++] = (poise_contact_phase){s, start[s], f - 1};
                start[s] = -1;
            }
        }

    /* Support foot. */
    int sup = -1;
    for (int f = 0; f < n; f++) {
        int l = out->planted[f * 2], r = out->planted[f * 2 + 1];
        if (sup >= 0 && out->planted[f * 2 + sup]) {
            /* keep */
        } else if (l && r) {
            if (sup < 0) { /* first contact with both feet: the longer-lasting one */
                int gl = f, gr = f;
                while (gl < n && out->planted[gl * 2])
                    gl++;
                while (gr < n && out->planted[gr * 2 + 1])
                    gr++;
                sup = gl > gr ? POISE_LEFT : POISE_RIGHT;
            } else
                sup = !sup;
        } else if (l)
            sup = POISE_LEFT;
        else if (r)
            sup = POISE_RIGHT;
        out->support[f] = (unsigned char)(sup < 0 ? POISE_RIGHT : sup);
    }
    /* Frames before the first contact take the first support foot. */
    if (sup >= 0) {
        int f0 = 0;
        while (f0 < n && !out->planted[f0 * 2] && !out->planted[f0 * 2 + 1])
            f0++;
        for (int f = 0; f < f0 && f0 < n; f++)
            out->support[f] = out->support[f0];
    }
    return 0;
}

double poise_contact_phase_slide(const poise_body *body, const poise_pose *poses,
                                 const poise_contact_phase *ph, double floor_y, double height) {
    poise_vec3 ref[POISE_MON_PER_FOOT];
    int have[POISE_MON_PER_FOOT] = {0};
    double slide = 0;
    for (int f = ph->first; f <= ph->last; f++) {
        poise_fk fk;
        poise_fk_compute(body, &poses[f], &fk);
        for (int m = 0; m < POISE_MON_PER_FOOT; m++) {
            poise_vec3 p = fk.monitor[ph->side][m];
            if (p.y - floor_y > height) continue; /* lifted (heel rising at toe-off) */
            if (!have[m]) {
                ref[m] = p, have[m] = 1;
                continue;
            }
            slide = fmax(slide, hypot(p.x - ref[m].x, p.z - ref[m].z));
        }
    }
    return slide;
}
