/* test_ramp.c -- the step generator never loses or adds a step. */
#include <math.h>
#include <stdint.h>

#include "minitest.h"
#include "ramp.h"

#define HZ 50000u

static uint32_t rng_state = 12345u;
static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}
static int32_t rnd_range(int32_t lo, int32_t hi) { return lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1)); }

/* Runs until idle; returns the net steps emitted and checks one step per tick at most. */
static int64_t run(ramp_t *r, uint64_t max_ticks, uint64_t *ticks_out)
{
    int64_t net = 0;
    uint64_t t = 0;
    while (!ramp_idle(r) && t < max_ticks) {
        int s = ramp_tick(r);
        CHECK(s >= -1 && s <= 1, "tick emitted %d steps", s);
        net += s;
        t++;
    }
    if (ticks_out)
        *ticks_out = t;
    return net;
}

static void test_random_moves_end_exactly_on_target(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 0);
    int64_t emitted = 0;
    for (int i = 0; i < 300; i++) {
        int32_t target = rnd_range(-200000, 200000);
        uint32_t v = (uint32_t)rnd_range(100, 40000), a = (uint32_t)rnd_range(100, 4000000),
                 d = (uint32_t)rnd_range(100, 4000000);
        int32_t before = r.pos;
        ramp_move_to(&r, target, v, a, d);
        uint64_t ticks;
        int64_t net = run(&r, 200000000u, &ticks);
        emitted += net;
        CHECK_EQ(r.pos, target);
        CHECK_EQ(net, (int64_t)target - before);
        CHECK_EQ(emitted, r.pos);
        CHECK(ramp_idle(&r), "move %d did not finish", i);
    }
}

static void test_cut_short_moves_keep_emitted_steps(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 1000);
    int64_t emitted = 1000;
    for (int i = 0; i < 300; i++) {
        int32_t target = rnd_range(-100000, 100000);
        ramp_move_to(&r, target, (uint32_t)rnd_range(2000, 40000), (uint32_t)rnd_range(1000, 400000),
                     (uint32_t)rnd_range(1000, 400000));
        uint32_t cut = (uint32_t)rnd_range(1, 200000);
        for (uint32_t k = 0; k < cut && !ramp_idle(&r); k++)
            emitted += ramp_tick(&r);
        int kind = (int)(rnd() % 3);
        if (kind == 0)
            ramp_stop(&r, (uint32_t)rnd_range(1000, 4000000)); /* quick stop */
        else if (kind == 1)
            ramp_move_to(&r, rnd_range(-100000, 100000), 20000, 100000, 100000); /* retarget, maybe behind */
        else
            ramp_halt(&r); /* driver disabled */
        emitted += run(&r, 200000000u, 0);
        CHECK_EQ(emitted, r.pos);
    }
}

static void test_trapezoid_cruise_and_ramps(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 0);
    const uint32_t v = 16000, a = 80000;
    ramp_move_to(&r, 160000, v, a, a); /* 10 s at 16000 steps/s */
    uint64_t t = 0;
    int64_t pos_at[3] = {0};
    uint64_t mark[3] = {HZ * 4, HZ * 5, HZ * 6}; /* cruise samples at 4, 5, 6 s */
    int m = 0;
    int32_t vmax = 0;
    while (!ramp_idle(&r)) {
        ramp_tick(&r);
        t++;
        if (ramp_velocity(&r) > vmax)
            vmax = ramp_velocity(&r);
        if (m < 3 && t == mark[m])
            pos_at[m++] = r.pos;
    }
    double cruise = (double)(pos_at[2] - pos_at[0]) / 2.0;
    CHECK(fabs(cruise - v) <= 1.0, "cruise %.2f steps/s, expected %u", cruise, v);
    CHECK(vmax <= (int32_t)v + 1, "peak speed %d above %u", vmax, v);
    double expect_s = 160000.0 / v + (double)v / a; /* cruise time + one ramp's worth */
    double took = (double)t / HZ;
    CHECK(fabs(took - expect_s) < 0.01, "move took %.4f s, trapezoid predicts %.4f s", took, expect_s);
}

static void test_stop_distance_matches_deceleration(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 0);
    ramp_run_at(&r, 20000, 1000000, 1000000);
    for (unsigned i = 0; i < HZ; i++)
        ramp_tick(&r);
    int32_t at = r.pos;
    ramp_stop(&r, 50000);
    run(&r, 100000000u, 0);
    double expect = 20000.0 * 20000.0 / (2 * 50000.0);
    CHECK(fabs((r.pos - at) - expect) < 10, "stopped after %d steps, v^2/2d = %.0f", r.pos - at, expect);
}

static void test_velocity_reversal_and_return(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 0);
    int64_t net = 0;
    ramp_run_at(&r, 30000, 200000, 200000);
    for (unsigned i = 0; i < HZ / 2; i++)
        net += ramp_tick(&r);
    ramp_run_at(&r, -30000, 200000, 200000);
    for (unsigned i = 0; i < HZ; i++)
        net += ramp_tick(&r);
    CHECK(ramp_velocity(&r) < -29000, "velocity %d after reversal", ramp_velocity(&r));
    ramp_move_to(&r, 0, 30000, 200000, 200000);
    net += run(&r, 100000000u, 0);
    CHECK_EQ(r.pos, 0);
    CHECK_EQ(net, 0);
}

static void test_targets_beyond_travel_are_clamped(void)
{
    ramp_t r;
    ramp_init(&r, HZ, 0);
    ramp_move_to(&r, INT32_MAX, 40000, 4000000, 4000000);
    CHECK(r.target == (int64_t)RAMP_TRAVEL_MAX << 32, "target not clamped to the travel range");
    ramp_move_to(&r, INT32_MIN, 40000, 4000000, 4000000);
    CHECK(r.target == -((int64_t)RAMP_TRAVEL_MAX << 32), "negative target not clamped");
}

void run_ramp_tests(void);
void run_ramp_tests(void)
{
    mt_run("ramp: 300 random moves end exactly on target", test_random_moves_end_exactly_on_target);
    mt_run("ramp: moves cut short keep exactly the emitted steps", test_cut_short_moves_keep_emitted_steps);
    mt_run("ramp: trapezoid cruises at v and takes s/v + v/a", test_trapezoid_cruise_and_ramps);
    mt_run("ramp: stop distance is v^2/2d", test_stop_distance_matches_deceleration);
    mt_run("ramp: velocity reversal and return to zero", test_velocity_reversal_and_return);
    mt_run("ramp: targets beyond +-2^30 are clamped", test_targets_beyond_travel_are_clamped);
}
