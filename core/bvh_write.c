/* BVH writer for any rig (poise/bvh.h): output that Blender and three.js read the
 * same way, with values printed so that reading them back gives the same doubles.
 *
 * Why the layout rules (docs/bvh.md has the long form):
 * - three.js adds OFFSET to position channels, Blender replaces OFFSET with them
 *   (and takes a missing position axis as 0). A joint that keeps position channels
 *   is therefore written with all three of them and OFFSET 0 0 0: every reader
 *   then computes the same local translation.
 * - A non-root joint whose translation never changes gets no position channels;
 *   its constant translation becomes its OFFSET (same motion, plain rig). */
#include "poise/bvh.h"

#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/atomic_file.h"

/* Indentation depth beyond which lines are no longer indented further (keeps the
 * output linear in size for pathological chains). */
#define MAX_INDENT 32

void poise_bvh_write_options_default(poise_bvh_write_options *opt) {
    opt->precision = -1;
    opt->keep_all_position_channels = 0;
}

typedef struct sbuf {
    char *s;
    size_t len, cap;
    int failed;
} sbuf;

static void sb_reserve(sbuf *b, size_t extra) {
    if (b->failed || b->len + extra + 1 <= b->cap) return;
    size_t cap = b->cap ? b->cap : 1 << 16;
    while (cap < b->len + extra + 1)
        cap *= 2;
    char *grown = realloc(b->s, cap);
    if (!grown) {
        b->failed = 1;
        return;
    }
    b->s = grown;
    b->cap = cap;
}

static void sb_put(sbuf *b, const char *s, size_t n) {
    sb_reserve(b, n);
    if (b->failed) return;
    memcpy(b->s + b->len, s, n);
    b->len += n;
    b->s[b->len] = '\0';
}

static void sb_str(sbuf *b, const char *s) {
    sb_put(b, s, strlen(s));
}

static void sb_indent(sbuf *b, int depth) {
    for (int i = 0; i < depth && i < MAX_INDENT; i++)
        sb_put(b, "\t", 1);
}

/* Prints v so that strtod gives v back: the shortest of %.15g..%.17g that does
 * (precision < 0), or with `precision` digits after the point. Always with '.'
 * as decimal point, whatever the C locale says. */
static void format_number(double v, int precision, char out[64]) {
    if (precision >= 0) {
        snprintf(out, 64, "%.*f", precision > 30 ? 30 : precision, v);
    } else {
        for (int digits = 15; digits <= 17; digits++) {
            snprintf(out, 64, "%.*g", digits, v);
            if (strtod(out, NULL) == v) break;
        }
    }
    const char *point = localeconv()->decimal_point;
    if (point && point[0] && point[0] != '.' && point[1] == '\0') {
        char *p = strchr(out, point[0]);
        if (p) *p = '.';
    }
}

static void sb_number(sbuf *b, double v, int precision) {
    char num[64];
    format_number(v, precision, num);
    sb_str(b, num);
}

/* Names must read back unchanged: the reader takes the rest of the line, trims
 * blanks and treats a trailing '{' as the block's brace. */
static int name_is_writable(const char *name) {
    size_t n = name ? strlen(name) : 0;
    if (n == 0) return 0;
    if (name[0] == ' ' || name[0] == '\t' || name[n - 1] == ' ' || name[n - 1] == '\t') return 0;
    if (name[n - 1] == '{') return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)name[i];
        if ((c < 0x20 && c != '\t') || c == 0x7f) return 0;
    }
    return 1;
}

static int validate(const poise_clip *clip, poise_error *err) {
    if (clip->njoints < 1) return poise_error_set(err, "expected a clip with at least one joint");
    if (clip->joints[0].parent != -1)
        return poise_error_set(err, "expected joint 0 '%s' to be the root (parent -1)",
                               clip->joints[0].name ? clip->joints[0].name : "");
    if (clip->nframes < 0 || clip->nchannels < 0)
        return poise_error_set(err, "expected non-negative frame and channel counts");
    if (!(clip->frame_time > 0) || !isfinite(clip->frame_time))
        return poise_error_set(err, "expected a positive frame time, found %g", clip->frame_time);
    if ((size_t)clip->nframes * (size_t)clip->nchannels > 0 && !clip->motion)
        return poise_error_set(err, "expected motion values for %d frames", clip->nframes);
    for (int j = 0; j < clip->njoints; j++) {
        const poise_clip_joint *jt = &clip->joints[j];
        const char *name = jt->name ? jt->name : "";
        if (!(jt->is_end_site && name[0] == '\0') && !name_is_writable(name))
            return poise_error_set(err,
                                   "joint %d: name '%s' cannot be written to BVH (expected a "
                                   "non-empty name without control characters, surrounding "
                                   "blanks or a trailing '{')",
                                   j, name);
        if (j > 0 && (jt->parent < 0 || jt->parent >= j))
            return poise_error_set(err,
                                   "joint %d '%s': expected one root and parents before children, "
                                   "found parent %d",
                                   j, name, jt->parent);
        if (j > 0 && clip->joints[jt->parent].is_end_site)
            return poise_error_set(err, "joint %d '%s': expected a parent that is not an End Site",
                                   j, name);
        if (jt->nchannels < 0 || jt->nchannels > 6 || (jt->is_end_site && jt->nchannels != 0))
            return poise_error_set(err, "joint %d '%s': expected 0..6 channels (0 on an End Site)",
                                   j, name);
        if (jt->nchannels > 0 &&
            (jt->first_channel < 0 || jt->first_channel + jt->nchannels > clip->nchannels))
            return poise_error_set(err, "joint %d '%s': channels %d..%d are outside the %d columns",
                                   j, name, jt->first_channel,
                                   jt->first_channel + jt->nchannels - 1, clip->nchannels);
        int seen = 0;
        for (int c = 0; c < jt->nchannels; c++) {
            int ch = (int)jt->channels[c];
            if (ch < 0 || ch > 5 || (seen & (1 << ch)))
                return poise_error_set(err,
                                       "joint %d '%s': expected each of the six channels at "
                                       "most once",
                                       j, name);
            seen |= 1 << ch;
        }
        for (int a = 0; a < 3; a++)
            if (!isfinite(jt->offset[a]))
                return poise_error_set(err, "joint %d '%s': OFFSET is not finite", j, name);
    }
    return 0;
}

/* One written column: a clip column, or a constant (an OFFSET written as a
 * position channel). */
typedef struct column {
    int src; /* clip column, or -1 */
    double constant;
} column;

typedef struct layout {
    int *keep_pos; /* per joint: write three position channels and OFFSET 0 */
    int *order;    /* joints in written (depth-first) order */
    int *children; /* child lists, concatenated in index order */
    int *first_child, *nchild;
    column *columns; /* written columns in order */
    int ncolumns;
} layout;

static void layout_free(layout *L) {
    free(L->keep_pos);
    free(L->order);
    free(L->children);
    free(L->first_child);
    free(L->nchild);
    free(L->columns);
}

static int translation_varies(const poise_clip *clip, int j) {
    const poise_clip_joint *jt = &clip->joints[j];
    for (int c = 0; c < jt->nchannels; c++) {
        if (jt->channels[c] > POISE_CH_ZPOS) continue;
        size_t col = (size_t)(jt->first_channel + c);
        double v0 = clip->motion[col];
        for (int f = 1; f < clip->nframes; f++)
            if (clip->motion[(size_t)f * (size_t)clip->nchannels + col] != v0) return 1;
    }
    return 0;
}

static int position_column(const poise_clip_joint *jt, int axis) {
    for (int c = 0; c < jt->nchannels; c++)
        if ((int)jt->channels[c] == axis) return jt->first_channel + c;
    return -1;
}

static int build_layout(const poise_clip *clip, const poise_bvh_write_options *opt, layout *L,
                        poise_error *err) {
    int n = clip->njoints;
    memset(L, 0, sizeof *L);
    L->keep_pos = calloc((size_t)n, sizeof *L->keep_pos);
    L->order = malloc(sizeof *L->order * (size_t)n);
    L->children = malloc(sizeof *L->children * (size_t)n);
    L->first_child = calloc((size_t)n, sizeof *L->first_child);
    L->nchild = calloc((size_t)n, sizeof *L->nchild);
    L->columns = malloc(sizeof *L->columns * (size_t)(6 * n));
    int *stack = malloc(sizeof *stack * (size_t)n);
    if (!L->keep_pos || !L->order || !L->children || !L->first_child || !L->nchild || !L->columns ||
        !stack) {
        free(stack);
        layout_free(L);
        return poise_error_set(err, "out of memory laying out %d joints", n);
    }
    /* child lists (counting sort by parent keeps index order) */
    for (int j = 1; j < n; j++)
        L->nchild[clip->joints[j].parent]++;
    for (int j = 1; j < n; j++)
        L->first_child[j] = L->first_child[j - 1] + L->nchild[j - 1];
    int *fill = calloc((size_t)n, sizeof *fill);
    if (!fill) {
        free(stack);
        layout_free(L);
        return poise_error_set(err, "out of memory laying out %d joints", n);
    }
    for (int j = 1; j < n; j++) {
        int p = clip->joints[j].parent;
        L->children[L->first_child[p] + fill[p]++] = j;
    }
    free(fill);
    /* depth-first pre-order: the order the reader will number the joints in */
    int top = 0, count = 0;
    stack[top++] = 0;
    while (top > 0) {
        int j = stack[--top];
        L->order[count++] = j;
        for (int k = L->nchild[j] - 1; k >= 0; k--)
            stack[top++] = L->children[L->first_child[j] + k];
    }
    free(stack);
    for (int j = 0; j < n; j++) {
        int ends = 0;
        for (int k = 0; k < L->nchild[j]; k++)
            ends += clip->joints[L->children[L->first_child[j] + k]].is_end_site;
        if (ends > 1) {
            layout_free(L);
            return poise_error_set(err, "joint %d '%s': expected at most one End Site, found %d", j,
                                   clip->joints[j].name, ends);
        }
    }
    for (int i = 0; i < n; i++) {
        int j = L->order[i];
        const poise_clip_joint *jt = &clip->joints[j];
        int has_pos = position_column(jt, 0) >= 0 || position_column(jt, 1) >= 0 ||
                      position_column(jt, 2) >= 0;
        L->keep_pos[j] =
            has_pos && (j == 0 || opt->keep_all_position_channels || translation_varies(clip, j));
        if (L->keep_pos[j]) {
            for (int a = 0; a < 3; a++) {
                column c = {position_column(jt, a), jt->offset[a]};
                L->columns[L->ncolumns++] = c;
            }
        }
        for (int c = 0; c < jt->nchannels; c++) {
            if (jt->channels[c] <= POISE_CH_ZPOS) continue;
            column col = {jt->first_channel + c, 0.0};
            L->columns[L->ncolumns++] = col;
        }
    }
    return 0;
}

/* The joint's constant translation (frame 0, or the OFFSET without frames). */
static void constant_translation(const poise_clip *clip, int j, double t[3]) {
    const poise_clip_joint *jt = &clip->joints[j];
    for (int a = 0; a < 3; a++) {
        int col = position_column(jt, a);
        t[a] = (col >= 0 && clip->nframes > 0) ? clip->motion[col] : jt->offset[a];
    }
}

static void write_joint_open(sbuf *b, const poise_clip *clip, const layout *L, int j, int depth,
                             int precision) {
    const poise_clip_joint *jt = &clip->joints[j];
    sb_indent(b, depth);
    if (jt->is_end_site) {
        /* the reader's default name needs no text; any other is kept after
         * "End Site" (Blender's and three.js's readers ignore it) */
        sb_str(b, "End Site");
        const char *parent = clip->joints[jt->parent].name;
        size_t np = strlen(parent);
        const char *name = jt->name ? jt->name : "";
        if (name[0] && !(strncmp(name, parent, np) == 0 && strcmp(name + np, "_end") == 0)) {
            sb_str(b, " ");
            sb_str(b, name);
        }
        sb_str(b, "\n");
    } else {
        sb_str(b, j == 0 ? "ROOT " : "JOINT ");
        sb_str(b, jt->name);
        sb_str(b, "\n");
    }
    sb_indent(b, depth);
    sb_str(b, "{\n");
    double t[3] = {0, 0, 0};
    if (!L->keep_pos[j]) constant_translation(clip, j, t);
    sb_indent(b, depth + 1);
    sb_str(b, "OFFSET");
    for (int a = 0; a < 3; a++) {
        sb_str(b, " ");
        sb_number(b, t[a], precision);
    }
    sb_str(b, "\n");
    if (jt->is_end_site) return;
    int nrot = 0;
    for (int c = 0; c < jt->nchannels; c++)
        nrot += jt->channels[c] > POISE_CH_ZPOS;
    int total = nrot + (L->keep_pos[j] ? 3 : 0);
    char head[32];
    snprintf(head, sizeof head, "CHANNELS %d", total);
    sb_indent(b, depth + 1);
    sb_str(b, head);
    if (L->keep_pos[j]) sb_str(b, " Xposition Yposition Zposition");
    static const char *const rot_names[3] = {" Xrotation", " Yrotation", " Zrotation"};
    for (int c = 0; c < jt->nchannels; c++)
        if (jt->channels[c] > POISE_CH_ZPOS) sb_str(b, rot_names[jt->channels[c] - POISE_CH_XROT]);
    sb_str(b, "\n");
}

static int write_hierarchy(sbuf *b, const poise_clip *clip, const layout *L, int precision,
                           poise_error *err) {
    int n = clip->njoints;
    /* explicit stack: entries >= 0 open a joint, -(j + 1) closes it */
    int *stack = malloc(sizeof *stack * (size_t)(2 * n));
    int *depth = malloc(sizeof *depth * (size_t)(2 * n));
    if (!stack || !depth) {
        free(stack);
        free(depth);
        return poise_error_set(err, "out of memory writing %d joints", n);
    }
    int top = 0;
    sb_str(b, "HIERARCHY\n");
    stack[top] = 0, depth[top++] = 0;
    while (top > 0) {
        top--;
        int e = stack[top], d = depth[top];
        if (e < 0) {
            sb_indent(b, d);
            sb_str(b, "}\n");
            continue;
        }
        write_joint_open(b, clip, L, e, d, precision);
        stack[top] = -(e + 1), depth[top++] = d;
        for (int k = L->nchild[e] - 1; k >= 0; k--)
            stack[top] = L->children[L->first_child[e] + k], depth[top++] = d + 1;
    }
    free(stack);
    free(depth);
    return 0;
}

static int write_motion(sbuf *b, const poise_clip *clip, const layout *L, int precision,
                        poise_error *err) {
    char line[64];
    sb_str(b, "MOTION\n");
    snprintf(line, sizeof line, "Frames: %d\n", clip->nframes);
    sb_str(b, line);
    sb_str(b, "Frame Time: ");
    sb_number(b, clip->frame_time, -1);
    sb_str(b, "\n");
    if (L->ncolumns == 0) return 0;
    for (int f = 0; f < clip->nframes && !b->failed; f++) {
        const double *row = clip->motion + (size_t)f * (size_t)clip->nchannels;
        for (int c = 0; c < L->ncolumns; c++) {
            double v = L->columns[c].src >= 0 ? row[L->columns[c].src] : L->columns[c].constant;
            if (!isfinite(v))
                return poise_error_set(err, "frame %d, column %d: expected a finite value", f,
                                       L->columns[c].src);
            if (c) sb_put(b, " ", 1);
            sb_number(b, v, precision);
        }
        sb_put(b, "\n", 1);
    }
    return 0;
}

int poise_bvh_format(const poise_clip *clip, const poise_bvh_write_options *opt, char **text,
                     size_t *len, poise_error *err) {
    poise_bvh_write_options defaults;
    poise_bvh_write_options_default(&defaults);
    if (!opt) opt = &defaults;
    *text = NULL;
    *len = 0;
    if (validate(clip, err)) return -1;
    layout L;
    if (build_layout(clip, opt, &L, err)) return -1;
    sbuf b = {0};
    int rc = write_hierarchy(&b, clip, &L, opt->precision, err);
    if (!rc) rc = write_motion(&b, clip, &L, opt->precision, err);
    layout_free(&L);
    if (!rc && b.failed) rc = poise_error_set(err, "out of memory formatting BVH");
    if (rc) {
        free(b.s);
        return -1;
    }
    *text = b.s;
    *len = b.len;
    return 0;
}

int poise_bvh_write(const char *path, const poise_clip *clip, const poise_bvh_write_options *opt,
                    poise_error *err) {
    char *text;
    size_t len;
    if (poise_bvh_format(clip, opt, &text, &len, err)) return poise_error_prefix(err, "%s", path);
    int rc = poise_atomic_write(path, text, len, err);
    free(text);
    return rc;
}
