/* The malformed-BVH corpus (tests/bvh-malformed/MANIFEST): every "error" case fails
 * with a message starting "<path>:<line>: " and containing its specific text, and
 * leaves the clip empty (never a partial clip); every "warn" case reads, holds the
 * rows present and carries the expected warning; every "roundtrip" case (inputs
 * the fuzzer found) reads and survives read -> write -> read exactly. Every .bvh in the folder must
 * be listed, so a new regression file cannot be forgotten. Run under ASan in CI. */
#define _POSIX_C_SOURCE 200809L
#include "check.h"
#include "test_bvh_util.h"

#define MAX_CASES 512

int main(void) {
    const char *src = check_env("POISE_SOURCE_DIR");
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/tests/bvh-malformed", src);
    char manifest[4200];
    snprintf(manifest, sizeof manifest, "%s/MANIFEST", dir);
    FILE *fp = fopen(manifest, "r");
    CHECK(fp != NULL, "cannot open %s", manifest);
    if (!fp) return check_done();
    char line[2048], *listed[MAX_CASES];
    int nlisted = 0, nerrors = 0, nwarns = 0, nroundtrips = 0;
    while (fgets(line, sizeof line, fp)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        char *fields[5] = {0};
        int nf = 0;
        for (char *tok = strtok(line, "\t"); tok && nf < 5; tok = strtok(NULL, "\t"))
            fields[nf++] = tok;
        CHECK(nf >= 4, "malformed manifest line (%d fields)", nf);
        if (nf < 4 || nlisted >= MAX_CASES) continue;
        listed[nlisted++] = strdup(fields[1]);
        char path[4400], prefix[4500];
        snprintf(path, sizeof path, "%s/%s", dir, fields[1]);
        snprintf(prefix, sizeof prefix, "%s:%s: ", path, fields[2]);
        poise_clip clip;
        poise_error err = {{0}};
        int rc = poise_bvh_read(path, NULL, &clip, &err);
        if (strcmp(fields[0], "error") == 0) {
            nerrors++;
            CHECK(rc != 0, "%s: expected an error, read %d joints", fields[1], clip.njoints);
            CHECK(strncmp(err.message, prefix, strlen(prefix)) == 0,
                  "%s: message '%s' does not start with '%s'", fields[1], err.message, prefix);
            CHECK(strstr(err.message, fields[3]) != NULL, "%s: message '%s' lacks '%s'", fields[1],
                  err.message, fields[3]);
            CHECK(clip.njoints == 0 && clip.joints == NULL && clip.motion == NULL &&
                      clip.nframes == 0 && clip.nwarnings == 0,
                  "%s: a partial clip was returned", fields[1]);
        } else if (strcmp(fields[0], "roundtrip") == 0) {
            nroundtrips++;
            CHECK(rc == 0, "%s: expected to read, failed: %s", fields[1], err.message);
            poise_clip back;
            if (rc == 0 && tb_roundtrip(&clip, NULL, &back, &err) == 0) {
                char why[512] = "";
                CHECK(tb_same_hierarchy(&clip, &back, why, sizeof why), "%s (%s): %s", fields[1],
                      fields[3], why);
                double e = tb_max_world_error(&clip, &back);
                CHECK(e == 0, "%s: round trip world error %.3g", fields[1], e);
                check_note("%s: round trip keeps %d joints, world error %.3g (%s)", fields[1],
                           back.njoints, e, fields[3]);
                poise_clip_free(&back);
            } else {
                CHECK(rc != 0, "%s: round trip failed: %s", fields[1], err.message);
            }
        } else {
            nwarns++;
            CHECK(rc == 0, "%s: expected a warning, failed: %s", fields[1], err.message);
            int found = 0;
            for (int i = 0; i < clip.nwarnings; i++)
                found |= strncmp(clip.warnings[i], prefix, strlen(prefix)) == 0 &&
                         strstr(clip.warnings[i], fields[3]) != NULL;
            CHECK(found, "%s: no warning '%s%s' among %d", fields[1], prefix, fields[3],
                  clip.nwarnings);
            int frames = nf > 4 ? atoi(fields[4]) : -1;
            CHECK(clip.nframes == frames, "%s: %d frames, expected %d", fields[1], clip.nframes,
                  frames);
            if (clip.nwarnings) check_note("%s: %s", fields[1], clip.warnings[0]);
        }
        if (rc) check_note("%s", err.message);
        poise_clip_free(&clip);
    }
    fclose(fp);
    check_note("%d error cases, %d warning cases, %d round-trip cases", nerrors, nwarns,
               nroundtrips);
    CHECK(nerrors >= 50, "expected at least 50 error cases, found %d", nerrors);

    /* every .bvh in the folder is listed */
    char **paths;
    int n = tb_find_bvh(dir, &paths);
    for (int i = 0; i < n; i++) {
        const char *base = strrchr(paths[i], '/') + 1;
        int in = 0;
        for (int k = 0; k < nlisted; k++)
            in |= strcmp(listed[k], base) == 0;
        CHECK(in, "%s is not listed in MANIFEST", base);
        free(paths[i]);
    }
    free(paths);
    for (int k = 0; k < nlisted; k++)
        free(listed[k]);
    return check_done();
}
