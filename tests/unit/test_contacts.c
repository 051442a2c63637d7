/* Foot contacts on a synthetic step: the left foot lifts 12 cm over frames 20-39
 * while the body stands on the right; noise near the thresholds must not flicker
 * the state (hysteresis); the support foot follows; phase slide measures only
 * on-floor points. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "poise/contacts.h"
#include "poise/lower_body.h"

int main(void) {
    poise_body body;
    poise_error err;
    CHECK(poise_body_init(&body, 1.75, &err) == 0, "%s", err.message);
    enum { N = 60 };
    static poise_pose poses[N];
    poise_pose rest;
    poise_pose_rest(&body, &rest);
    poise_xform feet[2];
    poise_lower_body_feet(&body, &rest, feet);
    poise_lb_options opt;
    poise_lower_body_options_default(&opt);
    for (int f = 0; f < N; f++) {
        poise_lb_input in;
        poise_lower_body_read(&body, &rest, POISE_RIGHT, &opt, &in);
        double lift = 0;
        if (f >= 20 && f < 40) lift = 0.12 * sin(POISE_PI * (f - 19) / 21.0);
        /* 2 mm of "noise" on the planted feet, alternating every frame. */
        double noise = (f % 2 ? 0.002 : -0.002);
        in.foot[POISE_LEFT].pos.y += lift + (lift == 0 ? noise : 0);
        in.foot[POISE_RIGHT].pos.y += noise;
        in.knee[POISE_LEFT] = lift > 0 ? 4 * lift : 0;
        poses[f] = rest;
        poise_lower_body_solve(&body, &in, &opt, &poses[f], NULL);
    }
    poise_contacts c;
    CHECK(poise_contacts_detect(&body, poses, N, 1.0 / 30, NULL, &c, &err) == 0, "%s", err.message);
    int left_lifted = 0, right_planted = 0, support_right = 0;
    for (int f = 0; f < N; f++) {
        right_planted += c.planted[2 * f + POISE_RIGHT];
        if (f >= 24 && f <= 36) left_lifted += !c.planted[2 * f + POISE_LEFT];
        if (f >= 20 && f < 40) support_right += c.support[f] == POISE_RIGHT;
    }
    check_note("floor %.4f m, %d phases, right planted %d/%d frames, left lifted %d/13 mid-swing "
               "frames, support right %d/20 swing frames",
               c.floor_y, c.nphases, right_planted, N, left_lifted, support_right);
    CHECK(fabs(c.floor_y) < 0.005, "floor estimate near 0");
    CHECK(right_planted == N, "the standing foot stays planted despite noise");
    CHECK(left_lifted == 13, "the lifted foot is off the floor once above height_off");
    CHECK(support_right == 20, "the support is the standing foot while the other swings");
    CHECK(c.nphases == 3, "phases: left before, left after, right throughout (%d)", c.nphases);
    for (int i = 0; i < c.nphases; i++) {
        double s = poise_contact_phase_slide(&body, poses, &c.phases[i], c.floor_y, 0.04);
        check_note("phase %d: %s %d-%d, slide %.2f mm", i, c.phases[i].side ? "right" : "left",
                   c.phases[i].first, c.phases[i].last, s * 1000);
        CHECK(s < 1e-6, "a foot that does not move does not slide");
    }
    poise_contacts_free(&c);

    /* A sliding foot: the right foot drifts 1 cm per frame on the floor. */
    for (int f = 0; f < N; f++) {
        poise_lb_input in;
        poise_lower_body_read(&body, &rest, POISE_LEFT, &opt, &in);
        in.foot[POISE_RIGHT].pos.z += 0.001 * f;
        poses[f] = rest;
        poise_lower_body_solve(&body, &in, &opt, &poses[f], NULL);
    }
    CHECK(poise_contacts_detect(&body, poses, N, 1.0 / 30, NULL, &c, &err) == 0, "%s", err.message);
    double slide = 0;
    for (int i = 0; i < c.nphases; i++)
        if (c.phases[i].side == POISE_RIGHT)
            slide =
                fmax(slide, poise_contact_phase_slide(&body, poses, &c.phases[i], c.floor_y, 0.04));
    check_note("right foot drifting 1 mm/frame (3 cm/s, below the speed threshold): slide %.1f mm",
               slide * 1000);
    CHECK(fabs(slide - 0.059) < 1e-3, "slide measured (%.4f m)", slide);
    poise_contacts_free(&c);

    CHECK(poise_contacts_detect(&body, poses, 0, 1.0 / 30, NULL, &c, &err) != 0, "no frames fail");
    CHECK(poise_contacts_detect(&body, poses, N, 0, NULL, &c, &err) != 0, "frame time 0 fails");
    return check_done();
}
