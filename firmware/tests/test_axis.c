/* test_axis.c -- CiA 402 axes, homing, limits and sweeps through the whole firmware
 * (SDO requests in, step pulses and frames out), with the recording test HAL. */
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "minitest.h"
#include "test_hal.h"

#define NODE 0x10
#define AX(n, idx) ((uint16_t)((idx) + 0x800 * ((n)-1)))

static uint32_t rd(uint16_t index, uint8_t sub)
{
    uint32_t v = 0xDEADBEEF;
    uint32_t a = th_sdo_read(NODE, index, sub, &v);
    CHECK_EQ(a, 0);
    return v;
}

static void wr(uint16_t index, uint8_t sub, uint32_t v, unsigned size)
{
    uint32_t a = th_sdo_write(NODE, index, sub, v, size);
    CHECK(a == 0, "write 0x%04X:%u = %u aborted with 0x%08X", index, sub, v, a);
}

static void enable(int n)
{
    wr(AX(n, 0x6040), 0, 0x06, 2);
    CHECK_EQ(rd(AX(n, 0x6041), 0) & 0x6F, 0x21);
    wr(AX(n, 0x6040), 0, 0x07, 2);
    CHECK_EQ(rd(AX(n, 0x6041), 0) & 0x6F, 0x23);
    wr(AX(n, 0x6040), 0, 0x0F, 2);
    CHECK_EQ(rd(AX(n, 0x6041), 0) & 0x6F, 0x27);
}

/* Profile-position set-point handshake; waits up to max_ms for target reached. */
static void move(int n, int32_t target, uint16_t extra_cw, uint32_t max_ms)
{
    wr(AX(n, 0x607A), 0, (uint32_t)target, 4);
    wr(AX(n, 0x6040), 0, 0x1F | extra_cw, 2);
    CHECK(rd(AX(n, 0x6041), 0) & 0x1000, "axis %d: no set-point acknowledge", n);
    wr(AX(n, 0x6040), 0, 0x0F, 2);
    for (uint32_t ms = 0; ms < max_ms && !(rd(AX(n, 0x6041), 0) & 0x0400); ms++)
        th_wait_ms(1);
}

static void test_state_machine_follows_controlword(void)
{
    th_power_on(NODE);
    CHECK_EQ(rd(0x6041, 0), 0x0640); /* SWITCH ON DISABLED, remote, at rest */
    enable(1);
    CHECK_EQ(rd(0x6041, 0), 0x0637);
    wr(0x6040, 0, 0x07, 2); /* disable operation */
    CHECK_EQ(rd(0x6041, 0) & 0x6F, 0x23);
    wr(0x6040, 0, 0x06, 2); /* shutdown */
    CHECK_EQ(rd(0x6041, 0) & 0x6F, 0x21);
    wr(0x6040, 0, 0x00, 2); /* disable voltage */
    CHECK_EQ(rd(0x6041, 0) & 0x4F, 0x40);
    enable(1);
    wr(0x6040, 0, 0x02, 2); /* quick stop */
    CHECK_EQ(rd(0x6041, 0) & 0x6F, 0x07);
    wr(0x6040, 0, 0x0F, 2); /* option code 6: back to OPERATION ENABLED */
    CHECK_EQ(rd(0x6041, 0) & 0x6F, 0x27);
    CHECK(th.enabled[0], "driver not enabled in OPERATION ENABLED");
}

static void test_profile_position_moves_are_exact(void)
{
    th_power_on(NODE);
    enable(1);
    move(1, 12345, 0, 20000);
    CHECK_EQ((int32_t)rd(0x6064, 0), 12345);
    CHECK_EQ(th.steps[0], 12345);
    move(1, 1000, 0x40, 20000); /* relative */
    CHECK_EQ((int32_t)rd(0x6064, 0), 13345);
    move(1, -7777, 0, 20000);
    CHECK_EQ((int32_t)rd(0x6064, 0), -7777);
    CHECK_EQ(th.steps[0], -7777);
}

static void test_quick_stop_keeps_emitted_steps(void)
{
    th_power_on(NODE);
    enable(2);
    wr(AX(2, 0x607A), 0, 60000, 4);
    wr(AX(2, 0x6040), 0, 0x1F, 2);
    wr(AX(2, 0x6040), 0, 0x0F, 2);
    th_wait_ms(700);
    wr(AX(2, 0x6040), 0, 0x02, 2);
    th_wait_ms(500);
    int32_t pos = (int32_t)rd(AX(2, 0x6064), 0);
    CHECK(pos > 0 && pos < 60000, "quick stop at %d should be mid-move", pos);
    CHECK_EQ(pos, th.steps[1]);
    CHECK_EQ(rd(AX(2, 0x6041), 0) & 0x6F, 0x07);
}

static void test_software_limits_clip_the_target(void)
{
    th_power_on(NODE);
    enable(4);
    wr(AX(4, 0x607D), 2, 5000, 4); /* max */
    move(4, 9000, 0, 20000);
    CHECK_EQ((int32_t)rd(AX(4, 0x6064), 0), 5000);
    CHECK(rd(AX(4, 0x6041), 0) & 0x0800, "internal limit bit 11 not set");
}

static void test_homing_on_home_switch_latches_the_edge(void)
{
    th_power_on(NODE);
    th_set_switch(0, 0, 5000, 1 << 30); /* axis 1 home switch active at and above 5000 */
    enable(1);
    wr(0x607C, 0, (uint32_t)-250, 4); /* home offset */
    wr(0x6060, 0, 6, 1);
    wr(0x6040, 0, 0x1F, 2);
    for (int ms = 0; ms < 20000 && !(rd(0x6041, 0) & 0x0400); ms++)
        th_wait_ms(1);
    uint32_t sw = rd(0x6041, 0);
    CHECK((sw & 0x3400) == 0x1400, "homing status 0x%04X, expected attained + target reached", sw);
    CHECK(sw & 0x4000, "homed bit 14 missing");
    /* the home position is the switch's boundary step (5000, its last active one), and the
       axis ends standing there with the home offset as its position */
    CHECK_EQ((int32_t)rd(0x6064, 0), -250);
    CHECK_EQ(th.steps[0], 5000);
}

static void test_homing_current_position(void)
{
    th_power_on(NODE);
    enable(3);
    wr(AX(3, 0x6098), 0, 35, 1);
    wr(AX(3, 0x607C), 0, 72000, 4);
    wr(AX(3, 0x6060), 0, 6, 1);
    wr(AX(3, 0x6040), 0, 0x1F, 2);
    CHECK_EQ((int32_t)rd(AX(3, 0x6064), 0), 72000);
    CHECK((rd(AX(3, 0x6041), 0) & 0x1400) == 0x1400, "method 35 not attained");
}

static void test_limit_switch_stops_and_raises_emcy(void)
{
    th_power_on(NODE);
    th_set_switch(1, 2, 3000, 1 << 30); /* axis 2 positive limit */
    can_frame_t start = {.id = 0, .dlc = 2, .data = {0x01, NODE}};
    th_rx(&start);
    enable(2);
    th.n_frames = 0;
    move(2, 10000, 0, 20000);
    int32_t pos = (int32_t)rd(AX(2, 0x6064), 0);
    CHECK(pos >= 3000 && pos < 4000, "stopped at %d, limit at 3000", pos);
    CHECK(rd(AX(2, 0x6041), 0) & 0x0800, "bit 11 not set at the limit");
    int emcy = 0;
    for (unsigned i = 0; i < th.n_frames; i++)
        if (th.frames[i].id == 0x080 + NODE && th.frames[i].data[0] == 0x11 && th.frames[i].data[1] == 0xFF)
            emcy = 1;
    CHECK(emcy, "no EMCY 0xFF11");
    move(2, 0, 0, 20000); /* away from the switch is allowed */
    CHECK_EQ((int32_t)rd(AX(2, 0x6064), 0), 0);
}

static int32_t beam(uint32_t t, const int32_t steps[4], uint8_t gain)
{
    (void)t;
    (void)gain;
    return 1000 + abs(steps[3]) * 10; /* changes with elevation: shows what was latched */
}

static void test_sweep_samples_at_constant_velocity_inside_the_window(void)
{
    th_power_on(NODE);
    th.detector = beam;
    can_frame_t start = {.id = 0, .dlc = 2, .data = {0x01, NODE}};
    th_rx(&start);
    enable(4);
    wr(0x2100, 1, 2000, 2);
    wr(0x2140, 1, 4, 1);
    wr(0x2140, 2, (uint32_t)-8000, 4);
    wr(0x2140, 3, 8000, 4);
    wr(0x2140, 4, 16000, 4);
    th.n_frames = 0;
    wr(0x2140, 5, 1, 1);
    for (int ms = 0; ms < 5000 && rd(0x2140, 6) != 5; ms++)
        th_wait_ms(1);
    CHECK_EQ(rd(0x2140, 6), 5);
    uint32_t kept = rd(0x2140, 8);
    /* 16000 increments at 16000 inc/s and 2000 samples/s: 2000 samples, +-1 at the ends */
    CHECK(kept >= 1999 && kept <= 2001, "sweep kept %u samples", kept);
    int32_t last_pos = 0, n = 0;
    uint32_t last_t = 0;
    uint8_t last_seq = 0;
    for (unsigned i = 0; i < th.n_frames; i++) {
        const can_frame_t *f = &th.frames[i];
        if (f->id == 0x180 + NODE) {
            uint32_t t = (uint32_t)f->data[1] | (uint32_t)f->data[2] << 8 | (uint32_t)f->data[3] << 16 |
                         (uint32_t)f->data[4] << 24;
            if (n > 0)
                CHECK_EQ(t - last_t, 500);
            last_t = t;
        }
        if (f->id != 0x280 + NODE)
            continue;
        int32_t pos = (int32_t)((uint32_t)f->data[5] << 8 | (uint32_t)f->data[6] << 16 | (uint32_t)f->data[7] << 24) >> 8;
        CHECK(pos >= -8000 && pos <= 8000, "sample at %d outside the window", pos);
        if (n > 0) {
            CHECK(pos - last_pos >= 7 && pos - last_pos <= 9, "step %d between samples, 8 expected", pos - last_pos);
            CHECK_EQ((uint8_t)(f->data[0] - last_seq), 1);
        }
        last_pos = pos;
        last_seq = f->data[0];
        n++;
    }
    CHECK_EQ(n, kept);
}

void run_axis_tests(void);
void run_axis_tests(void)
{
    mt_run("axis: the state machine follows the controlword (CiA 402)", test_state_machine_follows_controlword);
    mt_run("axis: profile-position moves end exactly on target", test_profile_position_moves_are_exact);
    mt_run("axis: quick stop mid-move keeps exactly the emitted steps", test_quick_stop_keeps_emitted_steps);
    mt_run("axis: software limits clip the target and set bit 11", test_software_limits_clip_the_target);
    mt_run("axis: homing method 19 latches the switch edge", test_homing_on_home_switch_latches_the_edge);
    mt_run("axis: homing method 35 sets the home offset", test_homing_current_position);
    mt_run("axis: a limit switch stops the axis and raises EMCY 0xFF11", test_limit_switch_stops_and_raises_emcy);
    mt_run("axis: a sweep samples at constant velocity inside its window", test_sweep_samples_at_constant_velocity_inside_the_window);
}
