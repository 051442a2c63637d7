/* Every BVH under $POISE_DATA (found by walking the directory, so new files are
 * covered): it reads; its unit is detected as SOURCES.md says and implies a
 * human height of 1.2-2.1 m; read -> write -> read keeps the hierarchy and every
 * world joint position within 1e-6 file units (also reported for the old fixed
 * %.6f printing, to show why the default prints exactly); bone lengths are
 * constant over the clip for joints whose translation does not vary. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "test_bvh_util.h"

/* The unit each known source uses (SOURCES.md); -1 for files not listed. */
static int expected_unit(const char *path) {
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    if (strstr(path, "bandai-namco")) return POISE_UNIT_CM;
    if (strcmp(base, "test_freebvh.bvh") == 0) return POISE_UNIT_CM; /* Mixamo */
    if (strncmp(base, "scaled_", 7) == 0) return POISE_UNIT_M;
    if (strcmp(base, "131_01.bvh") == 0 || strcmp(base, "01_01.bvh") == 0) return POISE_UNIT_CMU;
    if (strcmp(base, "example.bvh") == 0) return POISE_UNIT_INCH; /* bvhio, 72 units tall */
    return -1;
}

/* Largest change over the clip of |world(j) - world(parent)|, for joints whose
 * translation is constant, in file units. Sets *checked to the joints measured. */
static double bone_length_drift(const poise_clip *clip, int *checked) {
    poise_xform *w = malloc(sizeof *w * (size_t)clip->njoints);
    double *len0 = calloc((size_t)clip->njoints, sizeof *len0);
    int *constant = calloc((size_t)clip->njoints, sizeof *constant);
    double scale = poise_unit_scale_m(clip->unit), worst = 0;
    *checked = 0;
    for (int j = 1; j < clip->njoints; j++) {
        const poise_clip_joint *jt = &clip->joints[j];
        constant[j] = 1;
        for (int c = 0; c < jt->nchannels; c++) {
            if (jt->channels[c] > POISE_CH_ZPOS) continue;
            int col = jt->first_channel + c;
            for (int f = 1; f < clip->nframes; f++)
                if (clip->motion[(size_t)f * clip->nchannels + col] != clip->motion[col])
                    constant[j] = 0;
        }
        *checked += constant[j];
    }
    for (int f = 0; f < clip->nframes; f++) {
        poise_clip_world(clip, f, w);
        for (int j = 1; j < clip->njoints; j++) {
            if (!constant[j]) continue;
            double len = poise_v3_dist(w[j].pos, w[clip->joints[j].parent].pos) / scale;
            if (f == 0) len0[j] = len;
            double d = fabs(len - len0[j]);
            if (d > worst) worst = d;
        }
    }
    free(w);
    free(len0);
    free(constant);
    return worst;
}

static void check_file(const char *path) {
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    poise_clip clip, back, back6;
    poise_error err = {{0}};
    int rc = poise_bvh_read(path, NULL, &clip, &err);
    CHECK(rc == 0, "%s does not read: %s", path, err.message);
    if (rc) return;
    double scale = poise_unit_scale_m(clip.unit), height = poise_clip_height(&clip) * scale;
    int want = expected_unit(path);
    CHECK(clip.unit_detected == 1, "%s: unit not flagged as detected", base);
    if (want >= 0)
        CHECK((int)clip.unit == want, "%s: unit %s, expected %s", base, poise_unit_name(clip.unit),
              poise_unit_name((poise_unit)want));
    CHECK(height >= 1.2 && height <= 2.1, "%s: implied height %.3f m", base, height);
    /* implied heights in every unit, to show why the guess is unambiguous */
    char alts[256];
    int k = 0;
    for (int u = 0; u < POISE_UNIT_COUNT; u++)
        k += snprintf(alts + k, sizeof alts - (size_t)k, " %s=%.2f", poise_unit_name((poise_unit)u),
                      poise_clip_height(&clip) * poise_unit_scale_m((poise_unit)u));
    check_note("%s: %d joints, %d channels, %d frames, %.6g fps, unit %s, height %.3f m "
               "(as:%s), %d warnings",
               base, clip.njoints, clip.nchannels, clip.nframes, 1.0 / clip.frame_time,
               poise_unit_name(clip.unit), height, alts, clip.nwarnings);
    for (int i = 0; i < clip.nwarnings; i++)
        check_note("  warning: %s", clip.warnings[i]);

    rc = tb_roundtrip(&clip, NULL, &back, &err);
    CHECK(rc == 0, "%s: round trip failed: %s", base, err.message);
    if (rc == 0) {
        char why[512] = "";
        CHECK(tb_same_hierarchy(&clip, &back, why, sizeof why), "%s: hierarchy changed: %s", base,
              why);
        double e = tb_max_world_error(&clip, &back);
        CHECK(e <= 1e-6, "%s: round trip world error %.3g file units", base, e);
        poise_bvh_write_options six;
        poise_bvh_write_options_default(&six);
        six.precision = 6;
        double e6 = -1;
        if (tb_roundtrip(&clip, &six, &back6, &err) == 0) {
            e6 = tb_max_world_error(&clip, &back6);
            poise_clip_free(&back6);
        }
        int folded = 0;
        for (int j = 0; j < back.njoints; j++)
            folded += clip.joints[j].nchannels - back.joints[j].nchannels;
        check_note("%s: round trip max world error %.3g %s (exact printing), %.3g %s with %%.6f; "
                   "%d constant position channels folded into OFFSET",
                   base, e, poise_unit_name(clip.unit), e6, poise_unit_name(clip.unit), folded);
        poise_clip_free(&back);
    }

    int checked = 0;
    double drift = bone_length_drift(&clip, &checked);
    CHECK(drift <= 1e-6, "%s: bone length drifts by %.3g file units", base, drift);
    check_note("%s: bone lengths of %d constant-translation joints drift by at most %.3g %s", base,
               checked, drift, poise_unit_name(clip.unit));
    poise_clip_free(&clip);
}

int main(void) {
    const char *data = check_env("POISE_DATA");
    char **paths;
    int n = tb_find_bvh(data, &paths);
    CHECK(n >= 22, "expected the 22 bundled BVH files under %s, found %d", data, n);
    check_note("%d BVH files under %s", n, data);
    for (int i = 0; i < n; i++) {
        check_file(paths[i]);
        free(paths[i]);
    }
    free(paths);
    return check_done();
}
