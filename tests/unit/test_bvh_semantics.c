/* BVH semantics on small hand-made files, each with a hand-computed answer:
 * position channels on non-root joints replace OFFSET (per axis), rotation channels
 * compose in listed order, every spelling of the header lines and names reads the
 * same, frame-count mismatches warn and keep the rows, the writer's layout rules
 * hold (braces alone, three OFFSET values, folded constant translations), the
 * round trip is exact for mixed rotation orders on a long chain (and the error of
 * fixed %.6f printing is reported), unit detection and conversion. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "test_bvh_util.h"

static int parse_m(const char *text, poise_clip *clip, poise_error *err) {
    return tb_parse(text, strlen(text), "<test>", POISE_UNIT_M, clip, err);
}

static void test_position_channels_replace(void) {
    /* Root at (1,2,3) (its OFFSET 100,100,100 is replaced), turned 90 deg about Z.
     * Child OFFSET (10,0,0) with position channels (0,5,0): local translation is
     * (0,5,0), so world = (1,2,3) + Rz(90)(0,5,0) = (-4,2,3); adding the OFFSET
     * would give (-4,12,3). Its End Site (0,1,0) is at (-4,2,3) + (-1,0,0). */
    const char *text = "HIERARCHY\nROOT R\n{\n OFFSET 100 100 100\n"
                       " CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                       " JOINT C\n {\n  OFFSET 10 0 0\n"
                       "  CHANNELS 3 Xposition Yposition Zposition\n"
                       "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
                       "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 90 0 0 0 5 0\n";
    poise_clip clip;
    poise_error err = {{0}};
    CHECK(parse_m(text, &clip, &err) == 0, "parse: %s", err.message);
    poise_xform w[3];
    poise_clip_world(&clip, 0, w);
    CHECK_NEAR(w[0].pos.x, 1, 1e-12, "root x");
    CHECK_NEAR(w[0].pos.y, 2, 1e-12, "root y (OFFSET replaced)");
    CHECK_NEAR(w[1].pos.x, -4, 1e-12, "child x");
    CHECK_NEAR(w[1].pos.y, 2, 1e-12, "child y = 2 (replace), not 12 (add)");
    CHECK_NEAR(w[1].pos.z, 3, 1e-12, "child z");
    CHECK_NEAR(w[2].pos.x, -5, 1e-12, "end site x");
    CHECK(strcmp(clip.joints[2].name, "C_end") == 0 && clip.joints[2].is_end_site,
          "end site stored as joint 'C_end', got '%s'", clip.joints[2].name);
    /* rest pose uses OFFSETs */
    poise_clip_world(&clip, -1, w);
    CHECK_NEAR(w[1].pos.x, 110, 1e-12, "rest pose child x = 100 + 10");
    poise_clip_free(&clip);

    /* Only Yposition: X and Z come from OFFSET: local (10,5,0) -> Rz(90) -> (-5,10,0). */
    char partial[1024];
    snprintf(partial, sizeof partial, "%s", text);
    char *ch = strstr(partial, "CHANNELS 3 Xposition Yposition Zposition");
    memcpy(ch, "CHANNELS 1 Yposition                    ", 40);
    char *row = strstr(partial, "1 2 3 90 0 0 0 5 0");
    memcpy(row, "1 2 3 90 0 0 5    ", 18);
    CHECK(parse_m(partial, &clip, &err) == 0, "parse partial: %s", err.message);
    if (clip.njoints == 3) {
        poise_clip_world(&clip, 0, w);
        CHECK_NEAR(w[1].pos.x, 1 - 5, 1e-12, "partial: child x");
        CHECK_NEAR(w[1].pos.y, 2 + 10, 1e-12, "partial: child y (X from OFFSET rotated)");
        /* written: all three position channels and OFFSET 0 0 0; reads back the same */
        poise_clip back;
        CHECK(tb_roundtrip(&clip, NULL, &back, &err) == 0, "roundtrip: %s", err.message);
        CHECK(tb_max_world_error(&clip, &back) == 0, "partial position channels round trip");
        poise_clip_free(&back);
    }
    poise_clip_free(&clip);
    check_note("position channels replace OFFSET per axis: child at (-4,2,3) (adding would give "
               "(-4,12,3))");
}

/* 3x3 rotation about an axis, degrees, written out (independent of poise math). */
static void rot(int axis, double deg, double m[9]) {
    double c = cos(deg * POISE_PI / 180), s = sin(deg * POISE_PI / 180);
    double x[9] = {1, 0, 0, 0, c, -s, 0, s, c}, y[9] = {c, 0, s, 0, 1, 0, -s, 0, c},
           z[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(m, axis == 0 ? x : axis == 1 ? y : z, sizeof x);
}
static void mul(const double a[9], const double b[9], double r[9]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

static void test_rotation_order(void) {
    static const char *const orders[6] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    double worst = 0;
    for (int o = 0; o < 6; o++) {
        char text[1024];
        const char *ord = orders[o];
        snprintf(text, sizeof text,
                 "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 3 %crotation %crotation "
                 "%crotation\n End Site\n {\n  OFFSET 0.3 0.5 0.7\n }\n}\nMOTION\nFrames: 1\n"
                 "Frame Time: 0.1\n30 -40 50\n",
                 ord[0], ord[1], ord[2]);
        poise_clip clip;
        poise_error err = {{0}};
        CHECK(parse_m(text, &clip, &err) == 0, "order %s: %s", ord, err.message);
        poise_xform w[2];
        poise_clip_world(&clip, 0, w);
        double a[9], b[9], c[9], ab[9], r[9], deg[3] = {30, -40, 50};
        rot(ord[0] - 'X', deg[0], a), rot(ord[1] - 'X', deg[1], b), rot(ord[2] - 'X', deg[2], c);
        mul(a, b, ab), mul(ab, c, r); /* R = R_first * R_second * R_third */
        double e[3] = {r[0] * 0.3 + r[1] * 0.5 + r[2] * 0.7, r[3] * 0.3 + r[4] * 0.5 + r[5] * 0.7,
                       r[6] * 0.3 + r[7] * 0.5 + r[8] * 0.7};
        double d = poise_v3_dist(w[1].pos, poise_v3(e[0], e[1], e[2]));
        if (d > worst) worst = d;
        poise_clip_free(&clip);
    }
    CHECK(worst < 1e-12, "rotation channels compose in listed order: error %.3g", worst);
    check_note("six rotation orders compose as R = R_first R_second R_third: max error %.3g m",
               worst);
}

static void test_spellings(void) {
    /* The same clip in many spellings; all must read to identical values. */
    static const char *const variants[] = {
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n\tJOINT mixamorig:Left Arm\n\t{\n\t\tOFFSET 1 2 3\n"
        "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n"
        "\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: .0083333\n1 2 3 4 5 6 7 8 9\n"
        "-1 -2 -3 -4 -5 -6 -7 -8 -9\n",
        /* CRLF, tabs between numbers, trailing blanks, blank lines */
        "HIERARCHY\r\n\r\nROOT Hips\r\n{\r\n\tOFFSET\t0\t0\t0 \r\n\tCHANNELS 6 Xposition "
        "Yposition Zposition Zrotation Xrotation Yrotation\r\n\r\n\tJOINT mixamorig:Left Arm  "
        "\r\n\t{\r\n\t\tOFFSET 1.0 2.00 3e0\r\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n"
        "\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 1 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\n"
        "Frames:\t2\r\nFrame Time:\t0.0083333\r\n1\t2\t3\t4\t5\t6\t7\t8\t9\t\r\n\r\n"
        "-1 -2 -3 -4 -5 -6 -7 -8 -9\r\n\r\n",
        /* lone CR, BOM, lower-case keywords, brace on the name line, no colon space */
        "\xEF\xBB\xBFhierarchy\rroot Hips {\r offset 0 0 0\r channels 6 xposition yposition "
        "zposition zrotation xrotation yrotation\r joint mixamorig:Left Arm {\r  offset 1 2 3\r"
        "  channels 3 zrotation xrotation yrotation\r  end site {\r   offset 0 1 0\r  }\r }\r}\r"
        "motion\rframes:2\rframe time:0.0083333\r+1 2. 3 4 5 6 7 8 9\r-1 -2 -3 -4 -5 -6 -7 -8 "
        "-9",
        /* blanks around the colons, EndSite, spaces-only indentation, no final newline */
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\nJOINT   mixamorig:Left Arm\n{\nOFFSET 1 2 3\nCHANNELS 3 "
        "Zrotation Xrotation Yrotation\nEndSite\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames :  2\n"
        "Frame  Time :  8.3333e-3\n1 2 3 4 5 6 7 8 9\n-1 -2 -3 -4 -5 -6 -7 -8 -9",
    };
    poise_clip ref;
    poise_error err = {{0}};
    CHECK(parse_m(variants[0], &ref, &err) == 0, "reference spelling: %s", err.message);
    CHECK(ref.njoints == 3 && strcmp(ref.joints[1].name, "mixamorig:Left Arm") == 0,
          "name with ':' and a space kept: '%s'", ref.njoints > 1 ? ref.joints[1].name : "");
    CHECK_NEAR(ref.frame_time, 0.0083333, 1e-15, "Frame Time: .0083333");
    int ok = 0;
    for (size_t v = 1; v < sizeof variants / sizeof variants[0]; v++) {
        poise_clip c;
        int rc = parse_m(variants[v], &c, &err);
        CHECK(rc == 0, "variant %zu: %s", v, err.message);
        if (rc) continue;
        char why[256] = "";
        int same = tb_same_hierarchy(&ref, &c, why, sizeof why) && c.nchannels == ref.nchannels &&
                   memcmp(c.motion, ref.motion, sizeof(double) * 18) == 0 && c.nwarnings == 0 &&
                   memcmp(c.joints[1].offset, ref.joints[1].offset, sizeof(double) * 3) == 0;
        CHECK(same, "variant %zu reads differently: %s", v, why);
        ok += same;
        poise_clip_free(&c);
    }
    poise_clip_free(&ref);
    check_note("%d spellings (CRLF, lone CR, BOM, tabs, blank lines, case, brace on name line, "
               "'Frames:2', 'Frame Time :', EndSite) read identically",
               ok + 1);
}

static const char *small_clip(int header_frames, int rows, char *buf, size_t n) {
    int k = snprintf(buf, n,
                     "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition "
                     "Zposition\n End Site\n {\n  OFFSET 0 170 0\n }\n}\nMOTION\nFrames: %d\n"
                     "Frame Time: 0.008333\n",
                     header_frames);
    for (int r = 0; r < rows; r++)
        k += snprintf(buf + k, n - (size_t)k, "%d 0 0\n", r);
    return buf;
}

static void test_frame_count_mismatch(void) {
    char buf[4096];
    poise_clip c;
    poise_error err = {{0}};
    /* scaled_131_01 style: one more row than the header says */
    const char *t = small_clip(3, 4, buf, sizeof buf);
    CHECK(tb_parse(t, strlen(t), "more.bvh", -1, &c, &err) == 0, "%s", err.message);
    CHECK(c.nframes == 4 && c.nwarnings == 1 && strstr(c.warnings[0], "more.bvh:12:") &&
              strstr(c.warnings[0], "Frames: 3") && strstr(c.warnings[0], "4 rows"),
          "more rows: %d frames, warning '%s'", c.nframes, c.nwarnings ? c.warnings[0] : "");
    if (c.nwarnings) check_note("%s", c.warnings[0]);
    CHECK_NEAR(c.motion[3 * 3], 3, 0, "last row kept");
    poise_clip_free(&c);
    t = small_clip(10, 2, buf, sizeof buf);
    CHECK(tb_parse(t, strlen(t), "fewer.bvh", -1, &c, &err) == 0, "%s", err.message);
    CHECK(c.nframes == 2 && c.nwarnings == 1 && strstr(c.warnings[0], "Frames: 10") &&
              strstr(c.warnings[0], "2 rows"),
          "fewer rows: %d frames", c.nframes);
    CHECK(c.unit == POISE_UNIT_CM, "170-unit skeleton detected as cm, got %s",
          poise_unit_name(c.unit));
    poise_clip_free(&c);
    /* the max_frames option */
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.max_frames = 3;
    t = small_clip(3, 4, buf, sizeof buf);
    CHECK(poise_bvh_parse(t, strlen(t), "limit.bvh", &ro, &c, &err) != 0 &&
              strstr(err.message, "limit.bvh:17: expected at most 3 frames"),
          "max_frames limits rows: '%s'", err.message);
    t = small_clip(4, 4, buf, sizeof buf);
    CHECK(poise_bvh_parse(t, strlen(t), "limit.bvh", &ro, &c, &err) != 0 &&
              strstr(err.message, "limit.bvh:12: expected at most 3 frames"),
          "max_frames limits the header: '%s'", err.message);
}

/* A 30-joint chain, 10 cm bones, each joint in one of the six rotation orders, with
 * full-precision random angles: the exact printing round-trips with zero error;
 * fixed %.6f printing is measured to show why it is not the default. */
static void test_mixed_orders_long_chain(void) {
    enum { N = 30, F = 50 };
    static const char *const orders[6] = {
        "Xrotation Yrotation Zrotation", "Xrotation Zrotation Yrotation",
        "Yrotation Xrotation Zrotation", "Yrotation Zrotation Xrotation",
        "Zrotation Xrotation Yrotation", "Zrotation Yrotation Xrotation"};
    size_t cap = 1 << 20, k = 0;
    char *text = malloc(cap);
    k += (size_t)snprintf(text + k, cap - k,
                          "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 6 "
                          "Xposition Yposition Zposition %s\n",
                          orders[0]);
    for (int j = 1; j < N; j++)
        k += (size_t)snprintf(text + k, cap - k, "JOINT J%d\n{\nOFFSET 0 10 0\nCHANNELS 3 %s\n", j,
                              orders[j % 6]);
    k += (size_t)snprintf(text + k, cap - k, "End Site\n{\nOFFSET 0 10 0\n}\n");
    for (int j = 0; j < N; j++)
        k += (size_t)snprintf(text + k, cap - k, "}\n");
    k += (size_t)snprintf(text + k, cap - k, "MOTION\nFrames: %d\nFrame Time: 0.01\n", F);
    unsigned s = 12345;
    for (int f = 0; f < F; f++) {
        for (int c = 0; c < 3 + 3 * N; c++) {
            s = s * 1103515245u + 12345u;
            double v = ((s >> 8) / 16777216.0 - 0.5) * 360.0 + 1e-9 * (s & 255);
            k += (size_t)snprintf(text + k, cap - k, "%.17g ", v);
        }
        text[k - 1] = '\n';
    }
    poise_clip clip, exact, fixed6, fixed9;
    poise_error err = {{0}};
    CHECK(tb_parse(text, k, "chain", POISE_UNIT_CM, &clip, &err) == 0, "%s", err.message);
    free(text);
    poise_bvh_write_options wo;
    poise_bvh_write_options_default(&wo);
    CHECK(tb_roundtrip(&clip, &wo, &exact, &err) == 0, "%s", err.message);
    double e_exact = tb_max_world_error(&clip, &exact);
    wo.precision = 6;
    CHECK(tb_roundtrip(&clip, &wo, &fixed6, &err) == 0, "%s", err.message);
    double e6 = tb_max_world_error(&clip, &fixed6);
    wo.precision = 9;
    CHECK(tb_roundtrip(&clip, &wo, &fixed9, &err) == 0, "%s", err.message);
    double e9 = tb_max_world_error(&clip, &fixed9);
    CHECK(e_exact == 0, "exact printing round trip error %.3g cm", e_exact);
    CHECK(e6 > 1e-6, "expected %%.6f to exceed 1e-6 cm on this chain (%.3g)", e6);
    CHECK(e9 <= 1e-6, "%%.9f round trip error %.3g cm", e9);
    check_note("30-joint chain, 6 mixed rotation orders, 50 frames: world error exact %.3g cm, "
               "%%.6f %.3g cm, %%.9f %.3g cm",
               e_exact, e6, e9);
    poise_clip_free(&clip);
    poise_clip_free(&exact);
    poise_clip_free(&fixed6);
    poise_clip_free(&fixed9);
}

static void test_cmu_mixed_orders(void) {
    const char *data = check_env("POISE_DATA");
    const char *path = check_path(data, "cmu-bvh11/resources/131_01.bvh");
    poise_clip clip, back;
    poise_error err = {{0}};
    if (poise_bvh_read(path, NULL, &clip, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    int zyx = 0, zxy = 0;
    for (int j = 0; j < clip.njoints; j++) {
        char o[8];
        tb_rotation_order(&clip.joints[j], o);
        zyx += strcmp(o, "ZYX") == 0;
        zxy += strcmp(o, "ZXY") == 0;
    }
    CHECK(zyx > 0 && zxy > 0, "131_01 mixes orders: %d ZYX, %d ZXY joints", zyx, zxy);
    CHECK(tb_roundtrip(&clip, NULL, &back, &err) == 0, "%s", err.message);
    double e = tb_max_world_error(&clip, &back);
    CHECK(e <= 1e-6, "131_01 round trip %.3g", e);
    check_note("131_01: %d ZYX + %d ZXY joints, round trip world error %.3g cmu", zyx, zxy, e);
    /* the same clip in metres (scaled_131_01: 994 frames + a repeated last one)
     * agrees in metres, which pins the CMU unit at 0.0254/0.45 m */
    poise_clip m;
    if (poise_bvh_read(check_path(data, "cmu-bvh11/resources/scaled_131_01.bvh"), NULL, &m, &err) ==
        0) {
        poise_xform *a = malloc(sizeof *a * (size_t)clip.njoints),
                    *b = malloc(sizeof *b * (size_t)clip.njoints);
        double worst = 0;
        for (int f = 0; f < clip.nframes && f < m.nframes; f++) {
            poise_clip_world(&clip, f, a);
            poise_clip_world(&m, f, b);
            for (int j = 0; j < clip.njoints; j++) {
                double d = poise_v3_dist(a[j].pos, b[j].pos);
                if (d > worst) worst = d;
            }
        }
        CHECK(worst < 2e-5, "131_01 (cmu) vs scaled_131_01 (m): %.3g m apart", worst);
        check_note("131_01 in CMU units vs scaled_131_01 in metres: world positions within %.3g m",
                   worst);
        free(a);
        free(b);
        poise_clip_free(&m);
    }
    poise_clip_free(&back);
    poise_clip_free(&clip);
}

static void test_writer_layout(void) {
    /* B has constant position channels (folded into OFFSET), C varying ones. */
    const char *text = "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xposition "
                       "Yrotation\n JOINT B\n {\n  OFFSET 9 9 9\n  CHANNELS 6 Xposition "
                       "Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT C\n  {\n"
                       "   OFFSET 0 4 0\n   CHANNELS 2 Yposition Xrotation\n   End Site\n   {\n"
                       "    OFFSET 0 1 0\n   }\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n"
                       "10 1 20 1 2 3 30 40 50 5 60\n11 2 21 1 2 3 31 41 51 6 61\n";
    poise_clip clip, back;
    poise_error err = {{0}};
    CHECK(parse_m(text, &clip, &err) == 0, "%s", err.message);
    char *out;
    size_t len;
    CHECK(poise_bvh_format(&clip, NULL, &out, &len, &err) == 0, "%s", err.message);
    if (!out) return;
    int roots = 0, bad_brace = 0, bad_offset = 0;
    for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
        while (*line == '\t')
            line++;
        roots += strncmp(line, "ROOT ", 5) == 0;
        if (strchr(line, '{') && strcmp(line, "{") != 0) bad_brace++;
        if (strncmp(line, "OFFSET ", 7) == 0) {
            int n = 0;
            for (char *p = line + 6; *p; p++)
                n += (*p == ' ');
            bad_offset += n != 3;
        }
    }
    free(out);
    CHECK(roots == 1 && bad_brace == 0 && bad_offset == 0,
          "layout: %d ROOT, %d brace lines with more, %d OFFSET lines without 3 values", roots,
          bad_brace, bad_offset);
    CHECK(tb_roundtrip(&clip, NULL, &back, &err) == 0, "%s", err.message);
    /* root keeps its (partial) position channel as X Y Z; B folds (1,2,3) into OFFSET;
     * C keeps varying Yposition as three channels with OFFSET 0 0 0 */
    CHECK(back.joints[0].nchannels == 5 && back.joints[0].channels[0] == POISE_CH_XPOS,
          "root channels %d", back.joints[0].nchannels);
    CHECK(back.joints[1].nchannels == 3 && back.joints[1].offset[0] == 1 &&
              back.joints[1].offset[1] == 2 && back.joints[1].offset[2] == 3,
          "B: %d channels, OFFSET %g %g %g", back.joints[1].nchannels, back.joints[1].offset[0],
          back.joints[1].offset[1], back.joints[1].offset[2]);
    CHECK(back.joints[2].nchannels == 4 && back.joints[2].offset[0] == 0 &&
              back.joints[2].offset[1] == 0,
          "C: %d channels", back.joints[2].nchannels);
    double e = tb_max_world_error(&clip, &back);
    CHECK(e == 0, "layout round trip error %.3g", e);
    poise_clip_free(&back);

    /* atomic write: a good file, then a failing write leaves it untouched */
    const char *tmp = check_env("POISE_TMP");
    const char *path = check_path(tmp, "bvh_semantics_out.bvh");
    CHECK(poise_bvh_write(path, &clip, NULL, &err) == 0, "%s", err.message);
    CHECK(poise_bvh_read(path, NULL, &back, &err) == 0, "%s", err.message);
    CHECK(tb_max_world_error(&clip, &back) == 0, "file round trip");
    poise_clip_free(&back);
    free(clip.joints[1].name);
    clip.joints[1].name = malloc(8);
    strcpy(clip.joints[1].name, "bad {");
    CHECK(poise_bvh_write(path, &clip, NULL, &err) != 0 && strstr(err.message, path) &&
              strstr(err.message, "cannot be written"),
          "unwritable name refused: '%s'", err.message);
    CHECK(poise_bvh_read(path, NULL, &back, &err) == 0 && back.njoints == 4 &&
              strcmp(back.joints[1].name, "B") == 0,
          "old file intact after a failed write");
    poise_clip_free(&back);
    poise_clip_free(&clip);
}

static void test_units(void) {
    poise_unit u;
    poise_error err = {{0}};
    CHECK(poise_unit_parse("in", &u, &err) == 0 && u == POISE_UNIT_INCH, "parse in");
    CHECK(poise_unit_parse("cmu", &u, &err) == 0 && u == POISE_UNIT_CMU, "parse cmu");
    CHECK(poise_unit_parse("ft", &u, &err) != 0 && strstr(err.message, "'ft'"), "reject ft");
    CHECK_NEAR(poise_unit_scale_m(POISE_UNIT_CMU), 0.0564444444, 1e-9, "CMU unit");
    /* A 1.7 m (then 1.25 m and 2.05 m) stick figure in each unit is detected. */
    double heights[3] = {1.7, 1.25, 2.05};
    int right = 0, total = 0;
    for (int h = 0; h < 3; h++) {
        for (int unit = 0; unit < POISE_UNIT_COUNT; unit++) {
            double len = heights[h] / poise_unit_scale_m((poise_unit)unit);
            char text[512];
            snprintf(text, sizeof text,
                     "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition "
                     "Zposition\n End Site\n {\n  OFFSET 0 %.17g 0\n }\n}\nMOTION\nFrames: 1\n"
                     "Frame Time: 0.1\n0 0 0\n",
                     len);
            poise_clip c;
            if (tb_parse(text, strlen(text), "<u>", -1, &c, &err)) continue;
            total++;
            right += (int)c.unit == unit && c.unit_detected;
            CHECK((int)c.unit == unit, "%.2f m in %s detected as %s", heights[h],
                  poise_unit_name((poise_unit)unit), poise_unit_name(c.unit));
            /* conversion keeps metres */
            poise_xform w0[2], w1[2];
            poise_clip_world(&c, 0, w0);
            poise_clip_set_unit(&c, POISE_UNIT_MM);
            poise_clip_world(&c, 0, w1);
            CHECK_NEAR(w1[1].pos.y, w0[1].pos.y, 1e-12, "set_unit keeps metres");
            CHECK(c.unit_detected == (unit == POISE_UNIT_MM),
                  "set_unit clears unit_detected only when the unit changes");
            poise_clip_free(&c);
        }
    }
    check_note("unit detection: %d of %d stick figures (1.25/1.7/2.05 m in m, cm, mm, in, cmu)",
               right, total);
}

static void test_clip_helpers(void) {
    char buf[4096];
    const char *t = small_clip(5, 5, buf, sizeof buf);
    poise_clip c, d;
    poise_error err = {{0}};
    CHECK(tb_parse(t, strlen(t), "<h>", POISE_UNIT_CM, &c, &err) == 0, "%s", err.message);
    CHECK(poise_clip_copy(&d, &c, &err) == 0, "copy");
    CHECK(poise_clip_trim(&d, 1, 3, &err) == 0 && d.nframes == 3 && d.motion[0] == 1 &&
              d.motion[6] == 3,
          "trim 1:3 keeps rows 1..3");
    CHECK(poise_clip_trim(&d, 2, 5, &err) != 0 && d.nframes == 3, "trim out of range refused");
    CHECK(c.nframes == 5 && c.motion[0] == 0, "copy is deep");
    CHECK(poise_clip_find_joint(&c, "A_end") == 1 && poise_clip_find_joint(&c, "Z") == -1,
          "find_joint");
    poise_clip_free(&c);
    poise_clip_free(&d);
}

int main(void) {
    test_position_channels_replace();
    test_rotation_order();
    test_spellings();
    test_frame_count_mismatch();
    test_mixed_orders_long_chain();
    test_cmu_mixed_orders();
    test_writer_layout();
    test_units();
    test_clip_helpers();
    return check_done();
}
