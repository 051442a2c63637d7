/* `poise convert` on real clips, checked through the reader and FK:
 * - a unit round trip (--out-unit m, then back to the file's unit) keeps every
 *   world joint position of every frame within 1e-6 m, and so does the metre file;
 * - --frames A:B, A: and :B keep the right number of frames, and the first kept
 *   frame has the world positions of input frame A;
 * - hierarchy and names survive. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/bvh.h"

static const char *bin, *tmp, *data;

static int run(const char *args) {
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "'%s' convert %s > /dev/null", bin, args);
    int rc = system(cmd);
    CHECK(rc == 0, "command failed (%d): %s", rc, cmd);
    return rc;
}

static int load(const char *path, poise_clip *clip) {
    poise_error err;
    poise_clip_init(clip);
    int rc = poise_bvh_read(path, NULL, clip, &err);
    CHECK(rc == 0, "read %s: %s", path, rc ? err.message : "");
    return rc;
}

/* Largest world-position difference (metres) between frame fa of a and frame fb of b
 * over all joints, for n consecutive frames; -1 when the hierarchies differ. */
static double max_world_diff(const poise_clip *a, int fa, const poise_clip *b, int fb, int n) {
    if (a->njoints != b->njoints) return -1;
    for (int j = 0; j < a->njoints; j++)
        if (strcmp(a->joints[j].name, b->joints[j].name) ||
            a->joints[j].parent != b->joints[j].parent)
            return -1;
    poise_xform *wa = malloc(sizeof *wa * (size_t)a->njoints);
    poise_xform *wb = malloc(sizeof *wb * (size_t)b->njoints);
    double worst = 0;
    for (int k = 0; k < n && wa && wb; k++) {
        poise_clip_world(a, fa + k, wa);
        poise_clip_world(b, fb + k, wb);
        for (int j = 0; j < a->njoints; j++) {
            double d = fmax(fabs(wa[j].pos.x - wb[j].pos.x),
                            fmax(fabs(wa[j].pos.y - wb[j].pos.y), fabs(wa[j].pos.z - wb[j].pos.z)));
            if (!(d <= worst)) worst = d; /* NaN propagates as a failure */
        }
    }
    free(wa);
    free(wb);
    return worst;
}

static void round_trip(const char *rel) {
    const char *in = check_path(data, rel);
    const char *base = strrchr(rel, '/') + 1;
    poise_clip orig, m, back;
    if (load(in, &orig)) return;
    char m_path[4096], back_path[4096], args[16384];
    snprintf(m_path, sizeof m_path, "%s/rt_m_%s", tmp, base);
    snprintf(back_path, sizeof back_path, "%s/rt_back_%s", tmp, base);
    snprintf(args, sizeof args, "'%s' -o '%s' --out-unit m", in, m_path);
    if (run(args)) goto out_orig;
    snprintf(args, sizeof args, "'%s' -o '%s' --unit m --out-unit %s", m_path, back_path,
             poise_unit_name(orig.unit));
    if (run(args)) goto out_orig;
    if (load(m_path, &m)) goto out_orig;
    if (load(back_path, &back)) goto out_m;
    CHECK(m.nframes == orig.nframes && back.nframes == orig.nframes, "%s: frames %d %d %d", base,
          orig.nframes, m.nframes, back.nframes);
    CHECK(back.unit == orig.unit, "%s: back in %s", base, poise_unit_name(back.unit));
    int n = orig.nframes < m.nframes ? orig.nframes : m.nframes;
    double dm = max_world_diff(&orig, 0, &m, 0, n);
    double db = max_world_diff(&orig, 0, &back, 0, n);
    CHECK(dm >= 0 && dm <= 1e-6, "%s: metre copy differs by %.3g m", base, dm);
    CHECK(db >= 0 && db <= 1e-6, "%s: round trip differs by %.3g m", base, db);
    check_note("%-40s %s -> m -> %s over %d frames: max world difference %.2e m (m copy %.2e m)",
               base, poise_unit_name(orig.unit), poise_unit_name(back.unit), n, db, dm);
    poise_clip_free(&back);
out_m:
    poise_clip_free(&m);
out_orig:
    poise_clip_free(&orig);
}

static void trim(const char *rel, const char *range, int first, int count) {
    const char *in = check_path(data, rel);
    poise_clip orig, cut;
    if (load(in, &orig)) return;
    char out[4096], args[8192];
    snprintf(out, sizeof out, "%s/trim.bvh", tmp);
    snprintf(args, sizeof args, "'%s' -o '%s' --frames %s", in, out, range);
    if (!run(args) && !load(out, &cut)) {
        CHECK(cut.nframes == count, "--frames %s: %d frames, want %d", range, cut.nframes, count);
        double d = max_world_diff(&orig, first, &cut, 0, 1);
        double dl = max_world_diff(&orig, first + count - 1, &cut, count - 1, 1);
        CHECK(d >= 0 && d <= 1e-6, "--frames %s: first frame differs from input frame %d by %.3g m",
              range, first, d);
        CHECK(dl >= 0 && dl <= 1e-6, "--frames %s: last frame differs by %.3g m", range, dl);
        check_note("--frames %-10s %d frames; frame 0 = input frame %d (max diff %.1e m), last = "
                   "input frame %d",
                   range, cut.nframes, first, d, first + count - 1);
        poise_clip_free(&cut);
    }
    poise_clip_free(&orig);
}

int main(void) {
    bin = check_env("POISE_BIN");
    tmp = check_env("POISE_TMP");
    data = check_env("POISE_DATA");
    round_trip("assimp-testmodels/test/models/BVH/01_01.bvh");
    round_trip("cmu-bvh11/resources/131_01.bvh");
    round_trip("bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
               "dataset-1_walk_normal_001.bvh");
    round_trip("bvh-python/tests/test_freebvh.bvh");
    round_trip("bvhio/bvhio/tests/example.bvh");

    const char *cmu = "assimp-testmodels/test/models/BVH/01_01.bvh"; /* 2752 frames */
    trim(cmu, "100:339", 100, 240);
    trim(cmu, "2700:", 2700, 52);
    trim(cmu, ":9", 0, 10);
    trim(cmu, "5:5", 5, 1);
    return check_done();
}
