/* test_autorange.c -- gain-stage decisions and their hysteresis. */
#include "autorange.h"
#include "minitest.h"

static const autorange_cfg_t CFG = {7340032u, 655360u, 8300000u};

static void test_mid_range_stays(void)
{
    for (uint8_t s = 0; s < 8; s++) {
        CHECK_EQ(autorange_next(&CFG, s, 3000000), s);
        CHECK_EQ(autorange_next(&CFG, s, -3000000), s);
    }
}

static void test_high_steps_down_once_saturated_twice(void)
{
    CHECK_EQ(autorange_next(&CFG, 5, 7400000), 4);
    CHECK_EQ(autorange_next(&CFG, 5, -7400000), 4);
    CHECK_EQ(autorange_next(&CFG, 5, 8388607), 3);
    CHECK_EQ(autorange_next(&CFG, 1, 8388607), 0);
    CHECK_EQ(autorange_next(&CFG, 0, 8388607), 0);
}

static void test_low_rises_by_the_right_number_of_decades(void)
{
    CHECK_EQ(autorange_next(&CFG, 0, 1000), 3);    /* 1000 -> 1e6 counts */
    CHECK_EQ(autorange_next(&CFG, 2, 600000), 3);  /* just below up: one decade */
    CHECK_EQ(autorange_next(&CFG, 6, 10), 7);      /* capped at the top stage */
    CHECK_EQ(autorange_next(&CFG, 0, 0), 7);       /* darkness: most gain */
}

/* After any switch the new stage's expected value satisfies neither condition. */
static void test_hysteresis_no_immediate_return(void)
{
    for (int32_t raw = 1; raw < 8388607; raw = raw * 3 / 2 + 1) {
        for (uint8_t s = 0; s < 8; s++) {
            uint8_t n = autorange_next(&CFG, s, raw);
            if (n > s) {
                double expect = raw;
                for (uint8_t k = s; k < n; k++)
                    expect *= 10.0;
                CHECK(expect <= CFG.down_threshold, "raw %d stage %u -> %u expects %.0f > down", raw, s, n, expect);
            } else if (n < s && raw < (int32_t)CFG.saturation) {
                double expect = raw / 10.0;
                CHECK(expect >= CFG.up_threshold, "raw %d stage %u -> %u expects %.0f < up", raw, s, n, expect);
            }
            CHECK(n < 8, "stage %u out of range", n);
        }
    }
}

void run_autorange_tests(void);
void run_autorange_tests(void)
{
    mt_run("autorange: a mid-range value keeps its stage", test_mid_range_stays);
    mt_run("autorange: above down threshold -1, saturated -2", test_high_steps_down_once_saturated_twice);
    mt_run("autorange: below up threshold rises by whole decades", test_low_rises_by_the_right_number_of_decades);
    mt_run("autorange: a switch never satisfies the opposite threshold", test_hysteresis_no_immediate_return);
}
