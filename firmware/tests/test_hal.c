/* test_hal.c -- recording HAL for the unit tests and the fuzz target. */
#include "test_hal.h"

#include <string.h>

#include "app.h"
#include "hal.h"

test_hal_t th;

void th_reset(void)
{
    memset(&th, 0, sizeof th);
    for (int n = 0; n < 4; n++)
        for (int k = 0; k < 3; k++) {
            th.switch_lo[n][k] = 1;
            th.switch_hi[n][k] = 0;
        }
    th.interlock = true;
    th.lamp = true;
}

void th_power_on(uint8_t node_id)
{
    th_reset();
    app_init(node_id);
    app_process(0);
}

uint32_t hal_time_us(void) { return th.time_us; }
uint32_t hal_irq_save(void) { return 0; }
void hal_request_wakeup(uint32_t delay_us) { (void)delay_us; } /* the tests move time themselves */
void hal_irq_restore(uint32_t s) { (void)s; }

void hal_step_timer_start(uint32_t hz)
{
    th.step_timer_on = true;
    th.step_hz = hz;
}
void hal_step_timer_stop(void) { th.step_timer_on = false; }
void hal_axis_enable(uint8_t axis, bool on) { th.enabled[axis & 3] = on; }

void hal_axis_step(uint8_t axis, bool forward)
{
    axis &= 3;
    th.pulses[axis]++;
    th.steps[axis] += forward ? 1 : -1;
}

uint8_t hal_axis_switches(uint8_t axis)
{
    uint8_t r = 0;
    axis &= 3;
    for (int k = 0; k < 3; k++)
        if (th.switch_lo[axis][k] <= th.steps[axis] && th.steps[axis] <= th.switch_hi[axis][k])
            r |= (uint8_t)(1u << k);
    return r;
}

void hal_adc_start(uint32_t period_us)
{
    th.adc_on = true;
    th.adc_period_us = period_us;
    th.next_conversion_us = th.time_us + period_us;
}

/* Data-ready events that fall due by the present time. */
static void conversions(void)
{
    while (th.adc_on && (int32_t)(th.time_us - th.next_conversion_us) >= 0) {
        int32_t det = th.detector ? th.detector(th.next_conversion_us, th.steps, th.gain) : 1000000;
        th.conversions++;
        app_on_conversion(th.next_conversion_us, det, 3000000);
        th.next_conversion_us += th.adc_period_us;
    }
}
void hal_adc_stop(void) { th.adc_on = false; }
void hal_gain_select(uint8_t stage) { th.gain = stage; }
void hal_shutter(bool open) { th.shutter = open; }
bool hal_interlock_closed(void) { return th.interlock; }
bool hal_lamp_ready(void) { return th.lamp; }

bool hal_can_send(const can_frame_t *f)
{
    if (th.can_refuse)
        return false;
    if (th.n_frames < TH_FRAMES_MAX)
        th.frames[th.n_frames++] = *f;
    app_on_can_tx_done();
    return true;
}

void hal_can_recover(void) { app_on_can_error(APP_CAN_ERROR_ACTIVE); }

void th_tick(void)
{
    static unsigned ticks;
    uint32_t period = th.step_hz ? 1000000u / th.step_hz : 20u;
    th.time_us += period;
    if (th.step_timer_on)
        app_step_tick();
    conversions();
    if (++ticks % 5 == 0)
        app_process(5 * period);
}

void th_wait_ms(uint32_t ms)
{
    for (uint32_t i = 0; i < ms; i++) {
        if (th.step_timer_on) {
            uint32_t ticks = th.step_hz / 1000u;
            for (uint32_t k = 0; k < ticks; k++) {
                th.time_us += 1000000u / th.step_hz;
                app_step_tick();
                conversions();
                if (k % 5 == 4)
                    app_process(5 * (1000000u / th.step_hz));
            }
        } else {
            for (int k = 0; k < 10; k++) {
                th.time_us += 100;
                conversions();
            }
            app_process(1000);
        }
    }
}

void th_rx(const can_frame_t *f)
{
    app_on_can_rx(f);
    app_process(0);
}

unsigned th_take(can_frame_t *out, unsigned max)
{
    unsigned n = th.n_frames < max ? th.n_frames : max;
    memcpy(out, th.frames, n * sizeof *out);
    th.n_frames = 0;
    return n;
}

void th_set_switch(int axis, int kind, int32_t lo, int32_t hi)
{
    th.switch_lo[axis][kind] = lo;
    th.switch_hi[axis][kind] = hi;
}

/* One expedited SDO exchange; the answer is taken out of the frame log, other frames stay. */
static uint32_t sdo_exchange(uint8_t node, const uint8_t req[8], uint8_t resp[8])
{
    can_frame_t f = {.id = (uint16_t)(0x600u + node), .dlc = 8};
    memcpy(f.data, req, 8);
    unsigned before = th.n_frames;
    th_rx(&f);
    for (unsigned i = before; i < th.n_frames; i++) {
        if (th.frames[i].id == 0x580u + node) {
            memcpy(resp, th.frames[i].data, 8);
            memmove(&th.frames[i], &th.frames[i + 1], (th.n_frames - i - 1) * sizeof th.frames[0]);
            th.n_frames--;
            return 0;
        }
    }
    return 0xFFFFFFFFu; /* no answer */
}

uint32_t th_sdo_write(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, unsigned size)
{
    uint8_t req[8] = {(uint8_t)(0x23u | ((4u - size) << 2)), (uint8_t)index, (uint8_t)(index >> 8), sub};
    for (unsigned i = 0; i < size; i++)
        req[4 + i] = (uint8_t)(value >> (8 * i));
    uint8_t r[8];
    uint32_t e = sdo_exchange(node, req, r);
    if (e)
        return e;
    if (r[0] == 0x80)
        return (uint32_t)r[4] | ((uint32_t)r[5] << 8) | ((uint32_t)r[6] << 16) | ((uint32_t)r[7] << 24);
    return r[0] == 0x60 ? 0 : 0xFFFFFFFEu;
}

uint32_t th_sdo_read(uint8_t node, uint16_t index, uint8_t sub, uint32_t *value)
{
    uint8_t req[8] = {0x40, (uint8_t)index, (uint8_t)(index >> 8), sub};
    uint8_t r[8];
    uint32_t e = sdo_exchange(node, req, r);
    if (e)
        return e;
    if (r[0] == 0x80)
        return (uint32_t)r[4] | ((uint32_t)r[5] << 8) | ((uint32_t)r[6] << 16) | ((uint32_t)r[7] << 24);
    if ((r[0] & 0xE3) != 0x43)
        return 0xFFFFFFFEu;
    unsigned n = 4u - ((r[0] >> 2) & 3u);
    uint32_t v = 0;
    for (unsigned i = 0; i < n; i++)
        v |= (uint32_t)r[4 + i] << (8 * i);
    *value = v;
    return 0;
}
