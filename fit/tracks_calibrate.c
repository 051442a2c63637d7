/* poise_fit_tracks' subject calibration: the frames it uses (the most varied
 * poses plus the static trial), one Ceres problem of their poses, the bone
 * lengths and the tag placements, and the height restated after it
 * (docs/fitting.md, step 7 and fit7-fit9). */
#include <stdlib.h>

#include "fit_util.h"
#include "tracks_fit.h"

/* Each tag's placement on its own against the calibration frames' poses, held
 * (the rounds of a calibration that fits only placements or only bones:
 * --no-proportions, --no-placements). */
static int calibrate_placements(tracks_fit *T, const int *frames, int k, poise_pose *poses,
                                poise_error *err) {
    long max_obs = 0;
    for (int i = 0; i < k; i++)
        max_obs += 4 * T->count[frames[i]];
    int *cam = malloc(sizeof *cam * (size_t)max_obs);
    poise_xform *jw = malloc(sizeof *jw * (size_t)max_obs);
    poise_vec3 *tc = malloc(sizeof *tc * (size_t)max_obs);
    double(*px)[2] = malloc(sizeof *px * (size_t)max_obs);
    poise_fk *fk = malloc(sizeof *fk * (size_t)k);
    int rc = 0;
    if (!cam || !jw || !tc || !px || !fk) {
        rc = poise_error_set(err, "fit: out of memory");
        goto done;
    }
    for (int i = 0; i < k; i++)
        poise_fk_compute(&T->body, &poses[i], &fk[i]);
    for (int t = 0; t < T->ntags && !rc; t++) {
        int n = 0;
        for (int i = 0; i < k; i++) {
            int f = frames[i];
            for (long q = T->first[f]; q < T->first[f] + T->count[f]; q++) {
                long d = T->order[q];
                if (T->det_tag[d] != t) continue;
                for (int c = 0; c < 4; c++) {
                    cam[n] = T->det[d].camera;
                    jw[n] = fk[i].joint[T->tags[t].joint];
                    tc[n] = tracks_tag_corner(T->tags[t].size, c);
                    px[n][0] = T->det[d].corners[c][0], px[n][1] = T->det[d].corners[c][1];
                    n++;
                }
            }
        }
        if (n < 8) continue; /* seen in fewer than 2 calibration frames: keep nominal */
        if (poise_ceres_fit_placement(T->cams, cam, jw, tc, (const double(*)[2])px, n,
                                      T->opt->huber_px, &T->tags[t].pose, err))
            rc = poise_error_prefix(err, "tag %d", T->tags[t].id);
    }
done:
    free(cam), free(jw), free(tc), free(px), free(fk);
    return rc;
}

/* Up to `want` frames of [from, to) that are not flagged, spread evenly (the
 * first and the last such frame included), in order, into out. Returns how many. */
static int spread_frames(const unsigned char *flagged, int from, int to, int want, int *out) {
    int good = 0, n = 0;
    for (int f = from; f < to; f++)
        good += !flagged[f];
    if (want > good) want = good;
    for (int f = from, g = 0; f < to && n < want; f++) {
        if (flagged[f]) continue;
        int pick = want > 1 ? (int)((double)n * (good - 1) / (want - 1) + 0.5) : 0;
        if (g++ == pick) out[n++] = f;
    }
    return n;
}

/* Up to `want` unflagged frames chosen for the variety of their poses:
 * farthest-point sampling in joint-angle space (the root's position and
 * heading do not calibrate anything), from the first unflagged frame; into
 * out in frame order. Returns how many, or -1 out of memory. Evenly spread
 * frames gave a clip's idle, walk and turn as many frames as its range of
 * motion, whose few frames of neck flexion and arm abduction are what tell a
 * bone's length from its child's tags sliding along it (see docs/fitting.md,
 * "Calibration frames chosen for variety"). */
static int diverse_frames(const poise_pose *poses, const unsigned char *flagged, int nframes,
                          int want, int *out) {
    double *d = malloc(sizeof *d * (size_t)nframes);
    unsigned char *taken = calloc((size_t)nframes, 1);
    int n = 0;
    if (!d || !taken) {
        free(d), free(taken);
        return -1;
    }
    int next = -1;
    for (int f = 0; f < nframes && next < 0; f++)
        if (!flagged[f]) next = f;
    for (int f = 0; f < nframes; f++)
        d[f] = INFINITY;
    while (next >= 0 && n < want) {
        taken[next] = 1, out[n++] = next;
        int best = -1;
        for (int f = 0; f < nframes; f++) {
            if (flagged[f] || taken[f]) continue;
            double ss = 0;
            for (int a = 0; a < POISE_ANGLE_COUNT; a++) {
                double e = poses[f].angle[a] - poses[next].angle[a];
                ss += e * e;
            }
            if (ss < d[f]) d[f] = ss;
            if (best < 0 || d[f] > d[best]) best = f;
        }
        next = best;
    }
    n = 0; /* the chosen frames again, in frame order */
    for (int f = 0; f < nframes; f++)
        if (taken[f]) out[n++] = f;
    free(d), free(taken);
    return n;
}

int tracks_calibrate(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                     poise_error *err) {
    int good = 0;
    for (int f = 0; f < T->nframes; f++)
        good += !flagged[f];
    /* The last pass, from a subject already near: more frames (see
     * final_calibration_frames in poise/fit.h). */
    int last_pass = T->pass + 1 >= T->opt->calibration_passes;
    int want =
        T->pass > 0 && last_pass ? T->opt->final_calibration_frames : T->opt->calibration_frames;
    int k = want < good ? want : good;
    if (k < 2) return 0;
    /* Up to 3 frames of the neutral stance (spread over its range) join the
     * spread of the clip's frames. */
    int n0 = T->opt->neutral_first < 0 ? 0 : T->opt->neutral_first;
    int n1 = T->opt->neutral_end < T->nframes ? T->opt->neutral_end : T->nframes;
    int neutral_at[3];
    int nneutral = spread_frames(flagged, n0, n1, 3, neutral_at);
    if (T->opt->neutral_end > T->opt->neutral_first && nneutral == 0)
        return poise_error_set(err,
                               "fit: the neutral stance (frames %d..%d): no frame there has %d "
                               "observed corners",
                               T->opt->neutral_first, T->opt->neutral_end - 1, T->opt->min_corners);
    int kk = k + nneutral;
    int *frames = malloc(sizeof *frames * (size_t)kk);
    poise_pose *cp = malloc(sizeof *cp * (size_t)kk);
    unsigned char *neutral = calloc((size_t)kk, 1);
    if (!frames || !cp || !neutral) {
        free(frames), free(cp), free(neutral);
        return poise_error_set(err, "fit: out of memory");
    }
    if (diverse_frames(poses, flagged, T->nframes, k, frames) < 0) {
        free(frames), free(cp), free(neutral);
        return poise_error_set(err, "fit: out of memory");
    }
    for (int i = 0; i < k; i++)
        cp[i] = poses[frames[i]];
    /* A neutral frame the selection already picked is marked there, not added
     * twice (two pose blocks on the same corners would count them double). */
    int added = 0;
    for (int i = 0; i < nneutral; i++) {
        int at = -1;
        for (int q = 0; q < k && at < 0; q++)
            if (frames[q] == neutral_at[i]) at = q;
        if (at >= 0) {
            neutral[at] = 1;
        } else {
            frames[k + added] = neutral_at[i], cp[k + added] = poses[neutral_at[i]];
            neutral[k + added++] = 1;
        }
    }
    k += added;
    T->neutral_used = nneutral;
    int rc = 0;
    long total = 0;
    for (int i = 0; i < k; i++)
        total += 4 * T->count[frames[i]];
    poise_ceres_corner *all = malloc(sizeof *all * (size_t)total);
    int *frame_of = malloc(sizeof *frame_of * (size_t)total);
    if (!all || !frame_of) rc = poise_error_set(err, "fit: out of memory");
    if (!rc && T->opt->fit_placements && T->opt->fit_proportions) {
        /* One problem: poses, lengths and placements, placements held near the
         * nominal layout (sigma 1.5 cm, 8 deg, against 0.5 px corners: the
         * size of a hand-placed tag's error; a tag shifted round a limb also
         * turns with its surface. On studio4 at 10 frames/s with its range of
         * motion and --neutral: 4 deg gave 1.78 vs 2.31 mm MPJPE at 120
         * frames, but 60 calibration frames were worse than 120 (2.97 vs
         * 1.78 mm, the right forearm 1.9 % long), and a single pass landed
         * in a wrong basin at 90 frames (forearm +9.9 %), which the second
         * pass, from the first one's poses, left (2.41 mm). */
        int *tag_of = malloc(sizeof *tag_of * (size_t)(total > 0 ? total : 1));
        poise_xform *place = malloc(sizeof *place * (size_t)T->ntags);
        poise_xform *nominal = malloc(sizeof *nominal * (size_t)T->ntags);
        if (!tag_of || !place || !nominal) rc = poise_error_set(err, "fit: out of memory");
        int n = 0;
        for (int i = 0; i < k && !rc; i++) {
            int f = frames[i];
            for (long q = T->first[f]; q < T->first[f] + T->count[f]; q++) {
                long d = T->order[q];
                int t = T->det_tag[d];
                for (int c = 0; c < 4; c++, n++) {
                    all[n].camera = T->det[d].camera;
                    all[n].joint = T->tags[t].joint;
                    all[n].local = tracks_tag_corner(T->tags[t].size, c);
                    all[n].px[0] = T->det[d].corners[c][0], all[n].px[1] = T->det[d].corners[c][1];
                    frame_of[n] = i, tag_of[n] = t;
                }
            }
        }
        for (int t = 0; t < T->ntags && !rc; t++)
            place[t] = T->tags[t].pose, nominal[t] = T->nominal[t].pose;
        if (!rc) {
            poise_ceres_options o;
            poise_ceres_options_default(&o);
            o.max_iterations = 200; /* studio4 converges in 40-70 */
            o.hold_neck_twist = T->hold_neck_twist;
            /* A pass before the last only has to find the basin the last
             * refines: it stops once a step gains under 0.01 %. From the
             * layout both starts can crawl a near-gauge for 200 steps
             * (studio4 at 30 frames/s, a take with per-tag gaps: the neck
             * and thorax growing as the head tags slid 27 mm down the head,
             * 685 -> 672 over the last 140): 1e-4 there, 1.09 -> 1.13 mm and
             * the fit 2.4x faster; at 10 frames/s the first pass's 88 steps
             * became 13 (the whole fit 25.1 -> 9.4 s). */
            o.function_tolerance = last_pass ? 1e-8 : 1e-4;
            /* The second start only from the layout: a later pass starts from
             * the first one's subject, in its basin (studio4 10 frames/s:
             * calibration 14.1 -> 10.8 s, MPJPE unchanged). */
            o.second_start = T->pass == 0;
            o.threads = T->opt->threads;
            rc = poise_ceres_calibrate_subject(&T->body, T->cams, all, frame_of, tag_of, n, k,
                                               place, nominal, T->ntags, 0.015, 8 * POISE_DEG, 0.5,
                                               T->opt->huber_px, neutral, &o, cp, NULL, err);
        }
        for (int t = 0; t < T->ntags && !rc; t++)
            T->tags[t].pose = place[t];
        free(tag_of), free(place), free(nominal);
        free(frames), free(cp), free(neutral), free(all), free(frame_of);
        return rc;
    }
    for (int r = 0; r < T->opt->calibration_rounds && !rc; r++) {
        if (T->opt->fit_placements) rc = calibrate_placements(T, frames, k, cp, err);
        if (rc) break;
        if (T->opt->fit_proportions) {
            /* Proportions with the poses, placements fixed. The corners' local
             * positions are in their joint frames, so they hold under new lengths. */
            int n = 0;
            for (int i = 0; i < k; i++)
                n = tracks_append_frame_corners(T, frames[i], i, all, frame_of, n);
            poise_ceres_options o;
            poise_ceres_options_default(&o);
            o.max_iterations = 30;
            o.function_tolerance = 1e-7;
            o.hold_neck_twist = T->hold_neck_twist;
            rc = poise_ceres_calibrate_bones(&T->body, T->cams, all, frame_of, n, k,
                                             T->opt->huber_px, &o, cp, NULL, err);
        }
        for (int i = 0; i < k && !rc; i++) {
            signed char held[POISE_DOF_COUNT] = {0};
            rc = tracks_solve_frame(T, T->corners, frames[i], NULL, NULL, 0, &cp[i], held, NULL,
                                    err);
        }
    }
    free(frames), free(cp), free(neutral), free(all), free(frame_of);
    return rc;
}

/* The calibration fits the 16 poise_ceres_calibrated_bones; the rest
 * of the body (the collars' offsets from the chest, the head, hand and foot
 * lengths) stays scaled to the starting height. That height is re-estimated
 * from the calibrated bones, by the median of their ratios to the
 * height-scaled default (robust to one bone calibrating off), and the body is
 * rebuilt at it with the calibrated lengths kept (after each calibration pass,
 * so the next one works with it). The collar offsets matter: on studio4 (a
 * 1.68 m performer, fitted from the 1.70 m default) they sat 1.7 mm high and the
 * clavicles took it; restated (1.683 m), MPJPE 1.26 -> 0.89 mm at 30 frames/s. */
int tracks_restate_height(poise_body *body, poise_error *err) {
    enum { NB = POISE_CERES_CALIBRATED_BONES };
    const int *bones = poise_ceres_calibrated_bones;
    poise_body ref;
    if (poise_body_init(&ref, body->height, err)) return -1;
    double ratio[NB];
    for (int i = 0; i < NB; i++)
        ratio[i] = poise_body_length(body, bones[i]) / poise_body_length(&ref, bones[i]);
    poise_body out;
    if (poise_body_init(&out, body->height * fit_median(ratio, NB), err)) return -1;
    for (int i = 0; i < NB; i++)
        if (poise_body_set_length(&out, bones[i], poise_body_length(body, bones[i]), err))
            return -1;
    *body = out;
    return 0;
}
