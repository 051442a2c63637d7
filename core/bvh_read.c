/* BVH reader for any rig: grammar, checks and error messages (poise/bvh.h).
 *
 * The hierarchy is parsed without recursion (a joint's parent index is the stack),
 * so deeply nested input cannot exhaust the C stack. Motion rows are stored as
 * they are found, never pre-allocated from the "Frames:" header, so an absurd
 * frame count cannot allocate more than the text itself justifies. */
#include "poise/bvh.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bvh_lex.h"

/* More joints than any rig has; guards memory against hostile input. */
#define MAX_JOINTS 100000

typedef struct joint_info {
    int line; /* line of ROOT / JOINT / End Site */
    int has_offset;
    int channels_line; /* line of CHANNELS, 0 when none yet */
    int end_site_line; /* line of this joint's End Site, 0 when none yet */
} joint_info;

typedef struct parser {
    bvh_lex lx;
    long max_frames; /* opt->max_frames, at most INT_MAX */
    poise_clip_joint *joints;
    joint_info *info;
    int njoints, cap;
    int nchannels;
    double *values;
    size_t nvalues, cap_values;
} parser;

static const char *const channel_names[6] = {"Xposition", "Yposition", "Zposition",
                                             "Xrotation", "Yrotation", "Zrotation"};

void poise_bvh_read_options_default(poise_bvh_read_options *opt) {
    opt->unit = -1;
    opt->max_frames = 10000000L;
}

static void parser_free(parser *ps) {
    for (int j = 0; j < ps->njoints; j++)
        free(ps->joints[j].name);
    free(ps->joints);
    free(ps->info);
    free(ps->values);
}

static int out_of_memory(parser *ps, int line) {
    return bvh_fail(&ps->lx, line, "out of memory");
}

/* Describes a token for "found ..." (end of file / end of line when absent). */
static const char *found(const bvh_token *t, char buf[64], const char *none) {
    if (!t->s) return none;
    char q[64];
    snprintf(buf, 64, "'%s'", bvh_quote(t->s, t->n, q));
    return buf;
}

static int add_joint(parser *ps, int parent, const char *name, size_t len, int is_end_site,
                     int line) {
    if (ps->njoints >= MAX_JOINTS)
        return bvh_fail(&ps->lx, line, "expected at most %d joints", MAX_JOINTS);
    if (ps->njoints == ps->cap) {
        int cap = ps->cap ? 2 * ps->cap : 32;
        poise_clip_joint *j = realloc(ps->joints, sizeof *j * (size_t)cap);
        if (!j) return out_of_memory(ps, line);
        ps->joints = j;
        joint_info *in = realloc(ps->info, sizeof *in * (size_t)cap);
        if (!in) return out_of_memory(ps, line);
        ps->info = in;
        ps->cap = cap;
    }
    char *copy = malloc(len + 1);
    if (!copy) return out_of_memory(ps, line);
    memcpy(copy, name, len);
    copy[len] = '\0';
    poise_clip_joint *jt = &ps->joints[ps->njoints];
    memset(jt, 0, sizeof *jt);
    jt->name = copy;
    jt->parent = parent;
    jt->is_end_site = is_end_site;
    joint_info *in = &ps->info[ps->njoints];
    memset(in, 0, sizeof *in);
    in->line = line;
    ps->njoints++;
    return 0;
}

/* Joint names are the rest of the line, trimmed; a trailing '{' is the block's
 * opening brace. Sets *brace when it was there. */
static int read_name(parser *ps, const char *keyword, int line, const char **name, size_t *len,
                     int *brace, int allow_empty) {
    size_t n = bvh_rest_of_line(&ps->lx, name);
    *brace = 0;
    if (n > 0 && (*name)[n - 1] == '{') {
        *brace = 1;
        n--;
        while (n > 0 && ((*name)[n - 1] == ' ' || (*name)[n - 1] == '\t'))
            n--;
    }
    if (n == 0 && !allow_empty)
        return bvh_fail(&ps->lx, line, "expected a joint name after %s", keyword);
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)(*name)[i];
        if ((c < 0x20 && c != '\t') || c == 0x7f)
            return bvh_fail(&ps->lx, line,
                            "expected a joint name of printable characters after %s, found byte "
                            "0x%02x",
                            keyword, c);
    }
    *len = n;
    return 0;
}

static int expect_open_brace(parser *ps, int brace_on_line, const char *what, const char *name) {
    if (brace_on_line) return 0;
    bvh_token t;
    char buf[64];
    bvh_next(&ps->lx, &t);
    if (t.s && t.n == 1 && t.s[0] == '{') return 0;
    return bvh_fail(&ps->lx, t.line, "expected '{' after %s '%s', found %s", what, name,
                    found(&t, buf, "end of file"));
}

static int number_fail(parser *ps, const bvh_token *t, int rc, const char *where) {
    char q[64];
    const char *s = bvh_quote(t->s, t->n, q);
    if (rc == -2)
        return bvh_fail(&ps->lx, t->line, "expected a finite number %s, found '%s'", where, s);
    if (rc == -3)
        return bvh_fail(&ps->lx, t->line, "expected a number within double range %s, found '%s'",
                        where, s);
    return bvh_fail(&ps->lx, t->line, "expected a number %s, found '%s'", where, s);
}

static int read_offset(parser *ps, int j, int line) {
    joint_info *in = &ps->info[j];
    if (in->has_offset)
        return bvh_fail(&ps->lx, line, "expected one OFFSET in joint '%s', found a second",
                        ps->joints[j].name);
    bvh_token t;
    int count = 0;
    while (bvh_next_on_line(&ps->lx, &t)) {
        if (count < 3) {
            int rc = bvh_parse_number(t.s, t.n, &ps->joints[j].offset[count]);
            if (rc) return number_fail(ps, &t, rc, "in OFFSET");
        }
        count++;
    }
    if (count != 3) return bvh_fail(&ps->lx, line, "expected 3 OFFSET values, found %d", count);
    in->has_offset = 1;
    return 0;
}

static int read_channels(parser *ps, int j, int line) {
    poise_clip_joint *jt = &ps->joints[j];
    joint_info *in = &ps->info[j];
    char buf[64];
    if (jt->is_end_site)
        return bvh_fail(&ps->lx, line, "expected OFFSET or '}' in End Site, found CHANNELS");
    if (in->channels_line)
        return bvh_fail(&ps->lx, line,
                        "expected one CHANNELS in joint '%s', found a second (first at line %d)",
                        jt->name, in->channels_line);
    bvh_token t;
    bvh_next_on_line(&ps->lx, &t);
    if (!t.s || t.n != 1 || t.s[0] < '0' || t.s[0] > '6')
        return bvh_fail(&ps->lx, line, "expected a channel count 0..6 after CHANNELS, found %s",
                        found(&t, buf, "end of line"));
    int count = t.s[0] - '0', listed = 0;
    int seen[6] = {0};
    while (bvh_next_on_line(&ps->lx, &t)) {
        if (listed < count) {
            int c = -1;
            for (int k = 0; k < 6; k++)
                if (bvh_token_is(&t, channel_names[k])) c = k;
            if (c < 0)
                return bvh_fail(&ps->lx, line,
                                "expected a channel name (Xposition, Yposition, Zposition, "
                                "Xrotation, Yrotation or Zrotation), found unknown channel %s",
                                found(&t, buf, ""));
            if (seen[c])
                return bvh_fail(&ps->lx, line, "expected each channel once, found %s twice",
                                channel_names[c]);
            seen[c] = 1;
            jt->channels[listed] = (poise_channel)c;
        }
        listed++;
    }
    if (listed != count)
        return bvh_fail(&ps->lx, line, "expected %d channel names after CHANNELS %d, found %d",
                        count, count, listed);
    jt->nchannels = count;
    jt->first_channel = ps->nchannels;
    ps->nchannels += count;
    in->channels_line = line;
    return 0;
}

/* Opens a JOINT or End Site block under `parent`; the keyword was just read. */
static int open_child(parser *ps, int parent, const bvh_token *kw, int *cur) {
    poise_clip_joint *pj = &ps->joints[parent];
    joint_info *pin = &ps->info[parent];
    const char *name;
    size_t len;
    int brace, line = kw->line;
    if (pj->is_end_site)
        return bvh_fail(&ps->lx, line, "expected OFFSET or '}' in End Site, found %s",
                        bvh_token_is(kw, "JOINT") ? "JOINT" : "End Site");
    if (bvh_token_is(kw, "JOINT")) {
        if (read_name(ps, "JOINT", line, &name, &len, &brace, 0)) return -1;
        if (add_joint(ps, parent, name, len, 0, line)) return -1;
    } else {
        /* "End Site [name]" or "EndSite [name]" */
        if (bvh_token_is(kw, "End")) {
            bvh_token site;
            bvh_next_on_line(&ps->lx, &site);
            if (!bvh_token_is(&site, "Site") && !bvh_token_is(&site, "Site{")) {
                char buf[64];
                return bvh_fail(&ps->lx, line, "expected 'End Site', found 'End' followed by %s",
                                found(&site, buf, "end of line"));
            }
            if (bvh_token_is(&site, "Site{")) ps->lx.p--; /* leave the brace to read_name */
        }
        if (read_name(ps, "End Site", line, &name, &len, &brace, 1)) return -1;
        if (pin->end_site_line)
            return bvh_fail(&ps->lx, line,
                            "expected one End Site in joint '%s', found a second (first at line "
                            "%d)",
                            pj->name, pin->end_site_line);
        pin->end_site_line = line;
        if (len > 0) {
            if (add_joint(ps, parent, name, len, 1, line)) return -1;
        } else {
            char gen[POISE_ERROR_MAX];
            int n = snprintf(gen, sizeof gen, "%s_end", pj->name);
            if (n < 0 || (size_t)n >= sizeof gen)
                return bvh_fail(&ps->lx, line, "expected a shorter name for joint '%.40s...'",
                                pj->name);
            if (add_joint(ps, parent, gen, (size_t)n, 1, line)) return -1;
        }
    }
    *cur = ps->njoints - 1;
    return expect_open_brace(ps, brace, ps->joints[*cur].is_end_site ? "End Site" : "JOINT",
                             ps->joints[*cur].name);
}

static int parse_hierarchy(parser *ps) {
    bvh_lex *lx = &ps->lx;
    bvh_token t;
    char buf[64];
    bvh_next(lx, &t);
    if (!bvh_token_is(&t, "HIERARCHY"))
        return bvh_fail(lx, t.line, "expected HIERARCHY, found %s", found(&t, buf, "end of file"));
    bvh_next(lx, &t);
    if (!bvh_token_is(&t, "ROOT"))
        return bvh_fail(lx, t.line, "expected ROOT, found %s", found(&t, buf, "end of file"));
    const char *name;
    size_t len;
    int brace;
    if (read_name(ps, "ROOT", t.line, &name, &len, &brace, 0)) return -1;
    if (add_joint(ps, -1, name, len, 0, t.line)) return -1;
    if (expect_open_brace(ps, brace, "ROOT", ps->joints[0].name)) return -1;

    int cur = 0;
    while (cur >= 0) {
        poise_clip_joint *jt = &ps->joints[cur];
        bvh_next(lx, &t);
        if (!t.s)
            return bvh_fail(
                lx, t.line,
                "expected '}' closing joint '%s' (opened at line %d), found end of file", jt->name,
                ps->info[cur].line);
        if (bvh_token_is(&t, "OFFSET")) {
            if (read_offset(ps, cur, t.line)) return -1;
        } else if (bvh_token_is(&t, "CHANNELS")) {
            if (read_channels(ps, cur, t.line)) return -1;
        } else if (bvh_token_is(&t, "JOINT") || bvh_token_is(&t, "End") ||
                   bvh_token_is(&t, "EndSite")) {
            if (!ps->info[cur].has_offset)
                return bvh_fail(lx, t.line, "expected OFFSET in joint '%s' before its children",
                                jt->name);
            if (open_child(ps, cur, &t, &cur)) return -1;
        } else if (t.n == 1 && t.s[0] == '}') {
            if (!ps->info[cur].has_offset)
                return bvh_fail(lx, t.line, "expected OFFSET in %s '%s' before '}'",
                                jt->is_end_site ? "End Site" : "joint", jt->name);
            cur = jt->parent;
        } else if (bvh_token_is(&t, "MOTION") || bvh_token_is(&t, "ROOT")) {
            return bvh_fail(lx, t.line,
                            "expected '}' closing joint '%s' (opened at line %d), found %s",
                            jt->name, ps->info[cur].line, found(&t, buf, ""));
        } else {
            return bvh_fail(
                lx, t.line,
                "expected OFFSET, CHANNELS, JOINT, End Site or '}' in %s '%s', found %s",
                jt->is_end_site ? "End Site" : "joint", jt->name, found(&t, buf, ""));
        }
    }
    bvh_next(lx, &t);
    if (bvh_token_is(&t, "MOTION")) return 0;
    if (bvh_token_is(&t, "ROOT"))
        return bvh_fail(lx, t.line, "expected MOTION, found a second ROOT (one root is supported)");
    if (t.s && t.n == 1 && t.s[0] == '}')
        return bvh_fail(lx, t.line, "expected MOTION, found '}' (more '}' than '{')");
    return bvh_fail(lx, t.line, "expected MOTION after the hierarchy, found %s",
                    found(&t, buf, "end of file"));
}

/* "Frames: N" with any blanks around the colon (or none). */
static int parse_frames_line(parser *ps, long *frames, int *line_out) {
    bvh_lex *lx = &ps->lx;
    if (!bvh_skip_blank(lx))
        return bvh_fail(lx, lx->last_line, "expected 'Frames:' after MOTION, found end of file");
    int line = *line_out = lx->line;
    const char *s;
    size_t n = bvh_rest_of_line(lx, &s), i = 6;
    char buf[64];
    if (!bvh_starts_with(s, n, "Frames"))
        return bvh_fail(lx, line, "expected 'Frames:' after MOTION, found '%s'",
                        bvh_quote(s, n, buf));
    while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    if (i >= n || s[i] != ':')
        return bvh_fail(lx, line, "expected ':' after 'Frames', found '%s'", bvh_quote(s, n, buf));
    i++;
    while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    const char *num = s + i;
    size_t len = n - i, k = 0;
    if (len > 0 && num[0] == '+') k++;
    if (k >= len)
        return bvh_fail(lx, line, "expected a frame count after 'Frames:', found nothing");
    long value = 0;
    int too_big = 0;
    for (; k < len; k++) {
        if (num[k] < '0' || num[k] > '9')
            return bvh_fail(lx, line,
                            "expected a frame count (a whole number >= 0) after 'Frames:', found "
                            "'%s'",
                            bvh_quote(num, len, buf));
        int d = num[k] - '0';
        if (value > (LONG_MAX - d) / 10)
            too_big = 1;
        else
            value = value * 10 + d;
    }
    if (too_big || value > ps->max_frames)
        return bvh_fail(lx, line, "expected at most %ld frames, found 'Frames: %s'", ps->max_frames,
                        bvh_quote(num, len, buf));
    *frames = value;
    return 0;
}

/* "Frame Time: T" in every spelling seen: "Frame Time:\t.0083333", "Frame Time:0.033". */
static int parse_frame_time_line(parser *ps, double *frame_time, int *line_out) {
    bvh_lex *lx = &ps->lx;
    if (!bvh_skip_blank(lx))
        return bvh_fail(lx, lx->last_line,
                        "expected 'Frame Time:' after 'Frames:', found end of file");
    int line = *line_out = lx->line;
    const char *s;
    size_t n = bvh_rest_of_line(lx, &s), i = 5;
    char buf[64];
    if (!bvh_starts_with(s, n, "Frame"))
        return bvh_fail(lx, line, "expected 'Frame Time:' after 'Frames:', found '%s'",
                        bvh_quote(s, n, buf));
    while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    if (!bvh_starts_with(s + i, n - i, "Time"))
        return bvh_fail(lx, line, "expected 'Frame Time:' after 'Frames:', found '%s'",
                        bvh_quote(s, n, buf));
    i += 4;
    while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    if (i >= n || s[i] != ':')
        return bvh_fail(lx, line, "expected ':' after 'Frame Time', found '%s'",
                        bvh_quote(s, n, buf));
    i++;
    while (i < n && (s[i] == ' ' || s[i] == '\t'))
        i++;
    double v = 0;
    if (i >= n || bvh_parse_number(s + i, n - i, &v) || !(v > 0))
        return bvh_fail(lx, line,
                        "expected a positive frame time in seconds after 'Frame Time:', found '%s'",
                        bvh_quote(s + i, n - i, buf));
    *frame_time = v;
    return 0;
}

static int push_value(parser *ps, double v, int line) {
    if (ps->nvalues == ps->cap_values) {
        size_t cap = ps->cap_values ? 2 * ps->cap_values : 4096;
        double *grown = realloc(ps->values, cap * sizeof *grown);
        if (!grown) return out_of_memory(ps, line);
        ps->values = grown;
        ps->cap_values = cap;
    }
    ps->values[ps->nvalues++] = v;
    return 0;
}

/* One row per line, exactly nchannels values each. Returns the row count. */
static int parse_rows(parser *ps, long *rows_out) {
    bvh_lex *lx = &ps->lx;
    long rows = 0;
    char buf[64], where[96];
    while (bvh_skip_blank(lx)) {
        int line = lx->line;
        bvh_token t;
        int count = 0;
        if (ps->nchannels == 0) {
            bvh_next_on_line(lx, &t);
            return bvh_fail(lx, line,
                            "expected no motion values (the hierarchy has no channels), found %s",
                            found(&t, buf, ""));
        }
        if (rows >= ps->max_frames)
            return bvh_fail(lx, line, "expected at most %ld frames of motion", ps->max_frames);
        while (bvh_next_on_line(lx, &t)) {
            if (count < ps->nchannels) {
                double v;
                snprintf(where, sizeof where, "in frame %ld", rows);
                int rc = bvh_parse_number(t.s, t.n, &v);
                if (rc) return number_fail(ps, &t, rc, where);
                if (push_value(ps, v, line)) return -1;
            }
            count++;
        }
        if (count != ps->nchannels) {
            int last = !bvh_skip_blank(lx);
            return bvh_fail(lx, line, "expected %d values in frame %ld, found %d%s", ps->nchannels,
                            rows, count, last && count < ps->nchannels ? " (truncated file?)" : "");
        }
        rows++;
    }
    *rows_out = rows;
    return 0;
}

typedef struct named_index {
    const char *name;
    int index;
} named_index;

static int cmp_named(const void *a, const void *b) {
    const named_index *x = a, *y = b;
    int c = strcmp(x->name, y->name);
    return c ? c : (x->index > y->index) - (x->index < y->index);
}

/* Duplicate names are legal BVH but ambiguous for name-based rig maps: warn. */
static void warn_duplicate_names(parser *ps, poise_clip *clip) {
    named_index *order = malloc(sizeof *order * (size_t)clip->njoints);
    if (!order) return;
    for (int j = 0; j < clip->njoints; j++)
        order[j].name = clip->joints[j].name, order[j].index = j;
    qsort(order, (size_t)clip->njoints, sizeof *order, cmp_named);
    int reported = 0;
    for (int i = 1; i < clip->njoints && reported < 20; i++) {
        int a = order[i - 1].index, b = order[i].index;
        if (strcmp(order[i - 1].name, order[i].name) != 0) continue;
        poise_clip_warn(clip, "%s:%d: joint name '%s' is used twice (first at line %d)",
                        ps->lx.name, ps->info[b].line, clip->joints[b].name, ps->info[a].line);
        reported++;
    }
    free(order);
}

static int parse(parser *ps, poise_clip *clip) {
    if (parse_hierarchy(ps)) return -1;
    long frames = 0, rows = 0;
    int frames_line = 0, time_line = 0;
    double frame_time = 0;
    if (parse_frames_line(ps, &frames, &frames_line)) return -1;
    if (parse_frame_time_line(ps, &frame_time, &time_line)) return -1;
    if (parse_rows(ps, &rows)) return -1;
    if (ps->nchannels == 0) {
        rows = frames;
    } else if (rows == 0 && frames > 0) {
        return bvh_fail(&ps->lx, time_line,
                        "expected %ld frames of motion after 'Frame Time', found none", frames);
    }

    clip->joints = ps->joints;
    clip->njoints = ps->njoints;
    ps->joints = NULL;
    ps->njoints = 0;
    clip->nchannels = ps->nchannels;
    clip->nframes = (int)rows;
    clip->frame_time = frame_time;
    clip->motion = ps->values;
    ps->values = NULL;
    if (rows != frames)
        poise_clip_warn(clip,
                        "%s:%d: header says Frames: %ld but the file has %ld rows of motion; "
                        "using the %ld rows",
                        ps->lx.name, frames_line, frames, rows, rows);
    warn_duplicate_names(ps, clip);
    return 0;
}

int poise_bvh_parse(const char *text, size_t len, const char *name,
                    const poise_bvh_read_options *opt, poise_clip *clip, poise_error *err) {
    poise_bvh_read_options defaults;
    poise_bvh_read_options_default(&defaults);
    if (!opt) opt = &defaults;
    poise_clip_init(clip);
    parser ps;
    memset(&ps, 0, sizeof ps);
    ps.max_frames = opt->max_frames > 0 && opt->max_frames < INT_MAX ? opt->max_frames : INT_MAX;
    bvh_lex_init(&ps.lx, text ? text : "", text ? len : 0, name, err);
    if (opt->unit != -1 && (opt->unit < 0 || opt->unit >= POISE_UNIT_COUNT)) {
        return bvh_fail(&ps.lx, 1,
                        "expected a unit option of -1 (detect) or a poise_unit, found %d",
                        opt->unit);
    }
    if (parse(&ps, clip)) {
        parser_free(&ps);
        poise_clip_free(clip);
        return -1;
    }
    parser_free(&ps);
    if (opt->unit == -1) {
        clip->unit = poise_clip_guess_unit(clip);
        clip->unit_detected = 1;
    } else {
        clip->unit = (poise_unit)opt->unit;
        clip->unit_detected = 0;
    }
    return 0;
}

int poise_bvh_read(const char *path, const poise_bvh_read_options *opt, poise_clip *clip,
                   poise_error *err) {
    poise_clip_init(clip);
    FILE *fp = fopen(path, "rb");
    if (!fp) return poise_error_set(err, "%s: cannot open: %s", path, strerror(errno));
    char *text = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            cap = cap ? 2 * cap : 1 << 16;
            char *grown = realloc(text, cap);
            if (!grown) {
                free(text);
                fclose(fp);
                return poise_error_set(err, "%s: out of memory reading the file", path);
            }
            text = grown;
        }
        size_t got = fread(text + len, 1, cap - len, fp);
        len += got;
        if (got == 0) break;
    }
    int failed = ferror(fp);
    fclose(fp);
    if (failed) {
        free(text);
        return poise_error_set(err, "%s: read error", path);
    }
    int rc = poise_bvh_parse(text, len, path, opt, clip, err);
    free(text);
    return rc;
}
