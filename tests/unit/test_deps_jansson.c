/* Proves jansson links and works the way poise uses it: parse a rig-file-like
 * document (nested objects, arrays, doubles), read values back exactly, report a
 * syntax error with line and column, and serialise with sorted keys so the output
 * is byte-stable and re-parses to an equal value. */
#include <jansson.h>

#include <stdlib.h>
#include <string.h>

#include "check.h"

int main(void) {
    const char *text = "{\"cameras\": [{\"name\": \"cam0\", \"width\": 1280, \"fx\": 1000.25,\n"
                       "  \"dist\": [0.1, -0.05, 0, 0, 0.001]}], \"units\": \"m\"}";
    json_error_t jerr;
    json_t *root = json_loads(text, 0, &jerr);
    CHECK(root != NULL, "parse failed: %s (line %d)", jerr.text, jerr.line);
    if (!root) return check_done();

    json_t *cams = json_object_get(root, "cameras");
    CHECK(json_is_array(cams) && json_array_size(cams) == 1, "cameras is not a 1-element array");
    json_t *cam = json_array_get(cams, 0);
    CHECK(strcmp(json_string_value(json_object_get(cam, "name")), "cam0") == 0, "name");
    CHECK(json_integer_value(json_object_get(cam, "width")) == 1280, "width");
    CHECK_NEAR(json_real_value(json_object_get(cam, "fx")), 1000.25, 0.0, "fx");
    json_t *dist = json_object_get(cam, "dist");
    CHECK(json_array_size(dist) == 5, "dist has %zu values", json_array_size(dist));
    CHECK_NEAR(json_number_value(json_array_get(dist, 1)), -0.05, 0.0, "dist[1]");
    CHECK_NEAR(json_number_value(json_array_get(dist, 2)), 0.0, 0.0, "dist[2] (integer 0)");

    /* Serialise: sorted keys, compact, doubles round-trip exactly. */
    json_object_set_new(root, "height_m", json_real(1.7345678901234567));
    char *out = json_dumps(root, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17));
    CHECK(out != NULL, "json_dumps returned NULL");
    if (out) {
        check_note("serialised: %s", out);
        const char *want = "{\"cameras\":[{\"dist\":[0.10000000000000001,-0.050000000000000003,0,0,"
                           "0.001],\"fx\":1000.25,\"name\":\"cam0\",\"width\":1280}],"
                           "\"height_m\":1.7345678901234567,\"units\":\"m\"}";
        CHECK(strcmp(out, want) == 0, "serialised text differs:\n got  %s\n want %s", out, want);
        json_t *again = json_loads(out, 0, &jerr);
        CHECK(again && json_equal(again, root), "re-parsed document differs from the original");
        CHECK_NEAR(json_real_value(json_object_get(again, "height_m")), 1.7345678901234567, 0.0,
                   "height_m round trip");
        json_decref(again);
        free(out);
    }
    json_decref(root);

    /* Errors carry line and column (DESIGN.md: line/column in every parse error). */
    json_t *bad = json_loads("{\n  \"a\": [1, 2,\n  }", 0, &jerr);
    CHECK(bad == NULL, "malformed JSON parsed");
    check_note("malformed input: line %d, column %d: %s", jerr.line, jerr.column, jerr.text);
    CHECK(jerr.line == 3, "error line %d, expected 3", jerr.line);
    CHECK(jerr.column == 3, "error column %d, expected 3", jerr.column);
    json_decref(bad);

    check_note("jansson %s", JANSSON_VERSION);
    return check_done();
}
