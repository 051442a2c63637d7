/* Clips of any rig: ownership helpers and the forward kinematics of a BVH skeleton
 * (semantics in poise/clip.h). */
#include "poise/clip.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void poise_clip_init(poise_clip *clip) {
    memset(clip, 0, sizeof *clip);
    clip->unit = POISE_UNIT_CM;
    clip->frame_time = 1.0 / 30.0;
}

void poise_clip_free(poise_clip *clip) {
    if (!clip) return;
    for (int j = 0; j < clip->njoints; j++)
        free(clip->joints[j].name);
    free(clip->joints);
    free(clip->motion);
    for (int i = 0; i < clip->nwarnings; i++)
        free(clip->warnings[i]);
    free(clip->warnings);
    poise_clip_init(clip);
}

static char *dup_string(const char *s) {
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

int poise_clip_copy(poise_clip *dst, const poise_clip *src, poise_error *err) {
    poise_clip c = *src;
    c.joints = NULL, c.motion = NULL, c.warnings = NULL;
    c.njoints = 0, c.nwarnings = 0;
    size_t nvalues = (size_t)src->nframes * (size_t)src->nchannels;
    if (src->njoints > 0) {
        c.joints = calloc((size_t)src->njoints, sizeof *c.joints);
        if (!c.joints) goto oom;
        for (int j = 0; j < src->njoints; j++) {
            c.joints[j] = src->joints[j];
            c.joints[j].name = dup_string(src->joints[j].name ? src->joints[j].name : "");
            c.njoints = j + 1;
            if (!c.joints[j].name) goto oom;
        }
    }
    if (nvalues > 0 && src->motion) {
        c.motion = malloc(nvalues * sizeof *c.motion);
        if (!c.motion) goto oom;
        memcpy(c.motion, src->motion, nvalues * sizeof *c.motion);
    }
    if (src->nwarnings > 0) {
        c.warnings = calloc((size_t)src->nwarnings, sizeof *c.warnings);
        if (!c.warnings) goto oom;
        for (int i = 0; i < src->nwarnings; i++) {
            c.warnings[i] = dup_string(src->warnings[i]);
            c.nwarnings = i + 1;
            if (!c.warnings[i]) goto oom;
        }
    }
    *dst = c;
    return 0;
oom:
    poise_clip_free(&c);
    poise_clip_init(dst);
    return poise_error_set(err, "out of memory copying a clip of %d joints, %d frames",
                           src->njoints, src->nframes);
}

int poise_clip_find_joint(const poise_clip *clip, const char *name) {
    for (int j = 0; j < clip->njoints; j++)
        if (clip->joints[j].name && strcmp(clip->joints[j].name, name) == 0) return j;
    return -1;
}

poise_xform poise_clip_local(const poise_clip *clip, int frame, int j) {
    const poise_clip_joint *jt = &clip->joints[j];
    double t[3] = {jt->offset[0], jt->offset[1], jt->offset[2]};
    poise_quat q = poise_quat_identity();
    if (frame >= 0 && frame < clip->nframes && clip->motion) {
        const double *row = clip->motion + (size_t)frame * (size_t)clip->nchannels;
        for (int c = 0; c < jt->nchannels; c++) {
            double v = row[jt->first_channel + c];
            int ch = (int)jt->channels[c];
            if (ch <= POISE_CH_ZPOS)
                t[ch] = v; /* position channels replace the offset */
            else
                q = poise_quat_mul(q, poise_quat_about(ch - POISE_CH_XROT, v * POISE_DEG));
        }
    }
    double s = poise_unit_scale_m(clip->unit);
    poise_xform x = {q, poise_v3(t[0] * s, t[1] * s, t[2] * s)};
    return x;
}

void poise_clip_world(const poise_clip *clip, int frame, poise_xform *out) {
    for (int j = 0; j < clip->njoints; j++) {
        poise_xform local = poise_clip_local(clip, frame, j);
        int p = clip->joints[j].parent;
        /* parents come before children; anything else is treated as a root */
        out[j] = (p >= 0 && p < j) ? poise_xform_mul(out[p], local) : local;
    }
}

int poise_clip_trim(poise_clip *clip, int first, int last, poise_error *err) {
    if (first < 0 || last < first || last >= clip->nframes)
        return poise_error_set(err, "frames %d:%d are outside the clip's 0:%d", first, last,
                               clip->nframes - 1);
    int n = last - first + 1;
    size_t row = (size_t)clip->nchannels;
    if (row > 0) {
        memmove(clip->motion, clip->motion + (size_t)first * row, (size_t)n * row * sizeof(double));
        double *shrunk = realloc(clip->motion, (size_t)n * row * sizeof(double));
        if (shrunk) clip->motion = shrunk; /* keeping the larger block is harmless */
    }
    clip->nframes = n;
    return 0;
}

void poise_clip_set_unit(poise_clip *clip, poise_unit unit) {
    double k = poise_unit_scale_m(clip->unit) / poise_unit_scale_m(unit);
    if (unit != clip->unit) {
        for (int j = 0; j < clip->njoints; j++) {
            poise_clip_joint *jt = &clip->joints[j];
            for (int a = 0; a < 3; a++)
                jt->offset[a] *= k;
            for (int c = 0; c < jt->nchannels; c++) {
                if (jt->channels[c] > POISE_CH_ZPOS) continue;
                for (int f = 0; f < clip->nframes; f++)
                    clip->motion[(size_t)f * (size_t)clip->nchannels + (size_t)jt->first_channel +
                                 (size_t)c] *= k;
            }
        }
    }
    if (unit != clip->unit) clip->unit_detected = 0; /* the caller chose this unit */
    clip->unit = unit;
}

void poise_clip_warn(poise_clip *clip, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    char **grown = realloc(clip->warnings, sizeof *grown * (size_t)(clip->nwarnings + 1));
    if (!grown) return; /* a lost warning is better than a failed read */
    clip->warnings = grown;
    char *w = dup_string(buf);
    if (w) clip->warnings[clip->nwarnings++] = w;
}
