/* sil_board.c -- the virtual board of the SIL build: hal.h on a virtual clock.
 *
 * Its timers run free from power-on, as an MCU's do: the step tick falls on multiples
 * of its period, conversions on multiples of theirs, the periodic main loop on
 * multiples of the loop period; starting one only enables its interrupt.  So the phase
 * of a motion against the conversions never depends on when a host frame arrived.
 *
 * Events in time order: CAN bus frame ends, the step timer, the ADC data-ready and
 * the main loop (after every interrupt-like event, and at least every loop period).
 * At equal times the bus goes first, then the step tick, then the conversion, so
 * that a conversion latches the steps emitted at its own instant. */
#include <string.h>

#include "app.h"
#include "hal.h"
#include "sil_api.h"
#include "sil_bus.h"

static struct {
    uint64_t now;
    uint64_t boot;
    uint32_t clock_offset;
    int powered;
    /* step timer: tick k at step_t0 + k * 1e6 / step_hz */
    int step_on;
    uint32_t step_hz;
    uint64_t step_t0, step_k, step_next;
    /* ADC */
    int adc_on;
    uint32_t adc_period;
    uint64_t adc_next;
    sil_adc_fn adc_fn;
    /* main loop */
    uint32_t loop_period;
    uint64_t loop_next, loop_last;
    int loop_due;
    uint64_t wake_at;  /* timed work the firmware announced (0: none) */
    /* plant-facing state */
    int32_t phys[4];
    int stall[4];
    int enabled[4];
    struct {
        int32_t lo, hi;
        int on;
    } sw[4][3];
    uint8_t gain;
    int shutter;
    int interlock, lamp;
    int in_irq;
} b = {.loop_period = 100, .interlock = 1, .lamp = 1};

/* --- hal.h --------------------------------------------------------------------------- */

uint32_t hal_time_us(void) { return (uint32_t)(b.now - b.boot) + b.clock_offset; }
uint32_t hal_irq_save(void) { return 0; }   /* events never preempt each other here */

void hal_request_wakeup(uint32_t delay_us)
{
    uint64_t t = b.now + (delay_us ? delay_us : 1);
    if (!b.wake_at || t < b.wake_at)
        b.wake_at = t;
}
void hal_irq_restore(uint32_t state) { (void)state; }

/* First instant after `now` on the grid t0 + k * 1e6 / hz. */
static uint64_t next_on_grid(uint64_t t0, uint32_t hz, uint64_t now, uint64_t *k)
{
    uint64_t kk = ((now - t0) * hz) / 1000000u + 1;
    while (t0 + (kk * 1000000u) / hz <= now)
        kk++;
    *k = kk;
    return t0 + (kk * 1000000u) / hz;
}

void hal_step_timer_start(uint32_t hz)
{
    if (b.step_on && b.step_hz == hz)
        return;
    b.step_on = 1;
    b.step_hz = hz ? hz : 1;
    b.step_t0 = b.boot;
    b.step_next = next_on_grid(b.step_t0, b.step_hz, b.now, &b.step_k);
}

void hal_step_timer_stop(void) { b.step_on = 0; }
void hal_axis_enable(uint8_t axis, bool on) { b.enabled[axis & 3] = on; }

void hal_axis_step(uint8_t axis, bool forward)
{
    axis &= 3;
    if (!b.enabled[axis] || b.stall[axis])
        return; /* a disabled or stalled motor does not follow its pulses */
    b.phys[axis] += forward ? 1 : -1;
}

static int active(int axis, int kind)
{
    return b.sw[axis][kind].on && b.sw[axis][kind].lo <= b.phys[axis] && b.phys[axis] <= b.sw[axis][kind].hi;
}

uint8_t hal_axis_switches(uint8_t axis)
{
    axis &= 3;
    return (uint8_t)((active(axis, SIL_SW_HOME) ? HAL_SW_HOME : 0) | (active(axis, SIL_SW_NEG) ? HAL_SW_NEG_LIMIT : 0) |
                     (active(axis, SIL_SW_POS) ? HAL_SW_POS_LIMIT : 0));
}

/* The simulated ADC is ideal: always present, every frame good, no conversion missed, so
 * this port never calls app_on_adc_fault() and 0x2125 reads present, 0, 0. */
void hal_adc_start(uint32_t period_us)
{
    b.adc_on = 1;
    b.adc_period = period_us ? period_us : 1;
    uint64_t since = b.now - b.boot;
    b.adc_next = b.boot + (since / b.adc_period + 1) * b.adc_period;
}

void hal_adc_stop(void) { b.adc_on = 0; }
void hal_gain_select(uint8_t stage) { b.gain = stage & 7u; }
void hal_shutter(bool open) { b.shutter = open; }
bool hal_interlock_closed(void) { return b.interlock != 0; }
bool hal_lamp_ready(void) { return b.lamp != 0; }
bool hal_can_send(const can_frame_t *frame) { return bus_device_send(frame, b.now); }
void hal_can_recover(void) { bus_device_recover(b.now); }

/* --- event loop ------------------------------------------------------------------------ */

static uint64_t next_event(void)
{
    uint64_t t = b.loop_due ? b.now : b.loop_next;
    if (b.wake_at && b.wake_at < t)
        t = b.wake_at;
    uint64_t e = bus_next_event();
    if (e < t)
        t = e;
    if (b.step_on && b.step_next < t)
        t = b.step_next;
    if (b.adc_on && b.adc_next < t)
        t = b.adc_next;
    return t;
}

static void main_loop(void)
{
    uint64_t dt = b.now - b.loop_last;
    b.loop_last = b.now;
    if (b.wake_at && b.wake_at <= b.now)
        b.wake_at = 0; /* the firmware asks again if its work is still not due */
    if (b.loop_next <= b.now) /* the periodic pass keeps its grid whatever woke the loop */
        b.loop_next = b.boot + ((b.now - b.boot) / b.loop_period + 1) * b.loop_period;
    b.loop_due = 0;
    app_process((uint32_t)(dt > 0xFFFFFFFFu ? 0xFFFFFFFFu : dt));
}

int sil_run_until(uint64_t t_end, int stop_at_host_rx)
{
    if (!b.powered) {
        if (t_end > b.now)
            b.now = t_end;
        return 0;
    }
    int before = bus_host_pending();
    for (;;) {
        uint64_t t = next_event();
        if (t > t_end)
            break;
        b.now = t;
        if (bus_next_event() <= t) {
            bus_process(t);
            b.loop_due = 1;
        }
        if (b.step_on && b.step_next == t) {
            app_step_tick();
            b.step_k++;
            b.step_next = b.step_t0 + (b.step_k * 1000000u) / b.step_hz;
        }
        if (b.adc_on && b.adc_next == t) {
            int32_t det = 0, ref = 0;
            if (b.adc_fn)
                b.adc_fn(t, b.phys, b.gain, (uint32_t)b.shutter, &det, &ref);
            b.adc_next += b.adc_period;
            app_on_conversion(hal_time_us(), det, ref);
            b.loop_due = 1;
        }
        if (b.loop_due || b.loop_next <= t || (b.wake_at && b.wake_at <= t))
            main_loop();
        if (stop_at_host_rx && bus_host_pending() > before)
            return 1;
    }
    if (t_end > b.now)
        b.now = t_end;
    return 0;
}

/* --- sil_api.h -------------------------------------------------------------------------- */

int sil_abi_version(void) { return SIL_ABI_VERSION; }

void sil_power_on(uint32_t node_id, uint32_t clock_offset_us)
{
    bus_reset();
    b.boot = b.now;
    b.clock_offset = clock_offset_us;
    b.step_on = 0;
    b.adc_on = 0;
    b.gain = 0;
    b.shutter = 0;
    memset(b.enabled, 0, sizeof b.enabled);
    b.powered = 1;
    b.wake_at = 0;
    b.loop_last = b.now;
    app_init((uint8_t)node_id);
    main_loop();
}

uint64_t sil_now(void) { return b.now; }

int sil_busy(void)
{
    return (b.step_on ? SIL_BUSY_STEPPING : 0) | (b.adc_on ? SIL_BUSY_CONVERTING : 0) |
           (bus_busy() ? SIL_BUSY_BUS : 0) | ((b.loop_due || b.wake_at) ? SIL_BUSY_MAIN_LOOP : 0);
}

int sil_host_send(const sil_frame_t *f) { return bus_host_send(f, b.now); }
int sil_host_take(sil_frame_t *out, int max) { return bus_host_take(out, max); }
int sil_host_pending(void) { return bus_host_pending(); }
void sil_set_adc(sil_adc_fn fn) { b.adc_fn = fn; }

void sil_set_inputs(int interlock_closed, int lamp_ready)
{
    b.interlock = interlock_closed;
    b.lamp = lamp_ready;
    b.loop_due = 1; /* the inputs' interrupt wakes the main loop */
}

void sil_set_switch(int axis, int kind, int32_t lo, int32_t hi)
{
    if (axis < 0 || axis > 3 || kind < 0 || kind > 2)
        return;
    b.sw[axis][kind].lo = lo;
    b.sw[axis][kind].hi = hi;
    b.sw[axis][kind].on = lo <= hi;
}

int32_t sil_phys_steps(int axis) { return b.phys[axis & 3]; }
void sil_set_phys_steps(int axis, int32_t steps) { b.phys[axis & 3] = steps; }
void sil_set_stall(int axis, int stalled) { b.stall[axis & 3] = stalled; }

void sil_get_outputs(sil_outputs_t *o)
{
    o->gain_stage = b.gain;
    o->shutter_open = (uint32_t)b.shutter;
    o->step_timer_on = (uint32_t)b.step_on;
    o->adc_on = (uint32_t)b.adc_on;
    o->adc_period_us = b.adc_period;
    for (int i = 0; i < 4; i++)
        o->axis_enabled[i] = (uint32_t)b.enabled[i];
}

void sil_bus_stats(sil_bus_stats_t *o) { bus_stats(o); }
void sil_bus_fault(int kind, uint32_t count)
{
    bus_fault(kind, count, b.now);
    b.loop_due = 1;
}
void sil_set_main_loop_period(uint32_t us) { b.loop_period = us ? us : 1; }
uint32_t sil_frame_bits(uint32_t id, uint32_t dlc, const uint8_t *data) { return bus_frame_bits(id, dlc, data); }
