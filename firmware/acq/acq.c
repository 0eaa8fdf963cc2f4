/* acq.c -- conversions to samples to stream frames. */
#include "acq.h"

#include <string.h>

#include "autorange.h"
#include "emcy.h"
#include "hal.h"
#include "nmt.h"
#include "od.h"
#include "pdo.h"
#include "sample_fifo.h"

typedef enum { ACQ_IDLE = 0, ACQ_FREE = 1, ACQ_SWEEP = 2 } acq_state_t;

static struct {
    axis_t *axes;
    sample_fifo_t fifo;
    uint8_t state;
    bool claimed;           /* held by a sweep (acq_claim) */
    uint8_t seq;
    uint8_t stage;          /* stage of the conversion under way */
    uint32_t switch_t;      /* device time of the last gain switch */
    bool lost_pending;      /* flag the next kept sample */
    /* sweep window */
    uint8_t axis;
    int32_t from, to;
    bool entered, passed;
    uint32_t window_samples;
    /* frames of the sample being transmitted */
    can_frame_t frames[4];
    unsigned n_frames, next_frame;
    uint32_t reported_drops;
    uint32_t since_emcy_us;
} s;

static uint32_t period_us(void)
{
    uint32_t rate = g_od.acquisition.sample_rate ? g_od.acquisition.sample_rate : 1;
    return (1000000u + rate / 2) / rate;
}

static uint32_t on_rate(uint16_t id, int64_t v)
{
    (void)id;
    /* no rate change while converting, nor anywhere in a sweep: during its run-up and
     * run-out the ADC is idle, but the sweep's samples are defined by the rate */
    if (s.state != ACQ_IDLE || s.claimed)
        return SDO_ABORT_STATE;
    g_od.acquisition.conversion_period = (1000000u + (uint32_t)v / 2) / (uint32_t)v;
    return 0;
}

static uint32_t on_control(uint16_t id, int64_t v)
{
    (void)id;
    /* a sweep owns the acquisition from run-up to run-out (free-running conversions
     * started in its run-out would keep its end waiting for an empty FIFO) */
    if (s.state == ACQ_SWEEP || s.claimed)
        return SDO_ABORT_STATE;
    if (v == 1)
        return s.state == ACQ_FREE ? 0 : acq_start_free();
    acq_stop();
    return 0;
}

static uint32_t on_gain_threshold(uint16_t id, int64_t v)
{
    /* keep the hysteresis: up threshold x 10 must stay below the down threshold */
    uint32_t down = id == ODE_GAIN_DOWN_THRESHOLD ? (uint32_t)v : g_od.gain.down_threshold;
    uint32_t up = id == ODE_GAIN_UP_THRESHOLD ? (uint32_t)v : g_od.gain.up_threshold;
    return (uint64_t)up * 10u < down ? 0 : SDO_ABORT_INVALID_VALUE;
}

static void switch_gain(uint8_t stage, uint32_t t_us)
{
    s.stage = stage;
    s.switch_t = t_us;
    hal_gain_select(stage);
    g_od.gain.switch_count++;
}

/* A manual stage (or manual mode) takes effect at once while the ADC is idle; while it
 * converts, acq_on_conversion switches at the end of the conversion under way, so that
 * no conversion mixes two stages and each sample carries the stage it was converted at. */
static uint32_t on_manual_stage(uint16_t id, int64_t v)
{
    (void)id;
    if (s.state == ACQ_IDLE && g_od.gain.mode == 1 && v != s.stage)
        switch_gain((uint8_t)v, hal_time_us());
    return 0;
}

static uint32_t on_gain_mode(uint16_t id, int64_t v)
{
    (void)id;
    if (s.state == ACQ_IDLE && v == 1 && g_od.gain.manual_stage != s.stage)
        switch_gain(g_od.gain.manual_stage, hal_time_us());
    return 0;
}

static uint32_t on_position_axis(uint16_t id, int64_t v)
{
    (void)id;
    (void)v;
    /* the sweep sets it to its axis; samples still queued in the run-out are encoded
     * with the position axis of the moment they are sent */
    return s.state == ACQ_SWEEP || s.claimed ? SDO_ABORT_STATE : 0;
}

static const od_hook_t k_rate = {0, on_rate};
static const od_hook_t k_control = {0, on_control};
static const od_hook_t k_thr = {0, on_gain_threshold};
static const od_hook_t k_manual = {0, on_manual_stage};
static const od_hook_t k_mode = {0, on_gain_mode};
static const od_hook_t k_posaxis = {0, on_position_axis};

void acq_init(axis_t axes[])
{
    memset(&s, 0, sizeof s);
    s.axes = axes;
    sample_fifo_init(&s.fifo);
    s.stage = g_od.gain.mode == 1 ? g_od.gain.manual_stage : 0;
    hal_gain_select(s.stage);
    s.switch_t = hal_time_us() - 0x40000000u; /* power-on: no switch is recent */
    g_od.acquisition.conversion_period = period_us();
    od_set_hook(ODE_ACQUISITION_SAMPLE_RATE, &k_rate);
    od_set_hook(ODE_ACQUISITION_CONTROL, &k_control);
    od_set_hook(ODE_GAIN_DOWN_THRESHOLD, &k_thr);
    od_set_hook(ODE_GAIN_UP_THRESHOLD, &k_thr);
    od_set_hook(ODE_GAIN_MANUAL_STAGE, &k_manual);
    od_set_hook(ODE_GAIN_MODE, &k_mode);
    od_set_hook(ODE_ACQUISITION_POSITION_AXIS, &k_posaxis);
}

static void begin(uint8_t state)
{
    s.state = state;
    /* a switch made while idle (a manual stage just before the start) still flags the
     * first samples if its settling time is not over; an older one is forgotten */
    uint32_t now = hal_time_us();
    if ((uint32_t)(now - s.switch_t) >= g_od.gain_settling_time[s.stage])
        s.switch_t = now - 0x40000000u; /* no switch is recent */
    hal_adc_start(period_us());
}

uint32_t acq_start_free(void)
{
    if (nmt_state() != NMT_OPERATIONAL)
        return SDO_ABORT_STATE; /* samples travel in PDOs */
    begin(ACQ_FREE);
    return 0;
}

void acq_start_window(uint8_t n, int32_t from, int32_t to)
{
    s.axis = n;
    s.from = from;
    s.to = to;
    s.entered = s.passed = false;
    s.window_samples = 0;
    g_od.acquisition.position_axis = (uint8_t)(n + 1);
    begin(ACQ_SWEEP);
}

void acq_stop(void)
{
    if (s.state == ACQ_IDLE)
        return;
    hal_adc_stop();
    s.state = ACQ_IDLE;
}

void acq_claim(void) { s.claimed = true; }
void acq_release(void) { s.claimed = false; }

bool acq_running(void) { return s.state != ACQ_IDLE; }
bool acq_window_entered(void) { return s.entered; }
bool acq_window_passed(void) { return s.passed; }
uint32_t acq_window_samples(void) { return s.window_samples; }
unsigned acq_pending(void) { return sample_fifo_level(&s.fifo) + (s.n_frames - s.next_frame); }

static uint32_t mag(int32_t x) { return x < 0 ? (uint32_t)(-(int64_t)x) : (uint32_t)x; }

void acq_on_conversion(uint32_t t_us, int32_t det, int32_t ref)
{
    if (s.state == ACQ_IDLE)
        return;
    sample_t smp;
    smp.t_us = t_us;
    smp.det = det;
    smp.ref = ref;
    for (unsigned i = 0; i < 4; i++)
        smp.pos[i] = s.axes[i].ramp.pos; /* latched at this conversion */
    uint8_t flags = (uint8_t)(s.stage << SAMPLE_GAIN_STAGE_SHIFT);
    uint32_t sat = g_od.gain.saturation_level;
    if (mag(det) >= sat)
        flags |= SAMPLE_SATURATED_MASK;
    if (mag(ref) >= sat)
        flags |= SAMPLE_REFERENCE_SATURATED_MASK;
    /* the conversion averages over the period before t: it is settling if that window
     * overlaps the settling time after the switch (the first one after a switch always does) */
    if ((uint32_t)(t_us - s.switch_t) < g_od.gain_settling_time[s.stage] + g_od.acquisition.conversion_period)
        flags |= SAMPLE_SETTLING_MASK;
    if (!g_od.shutter.state)
        flags |= SAMPLE_SHUTTER_CLOSED_MASK;

    bool keep = true;
    if (s.state == ACQ_SWEEP) {
        int32_t p = smp.pos[s.axis];
        bool inside = s.to >= s.from ? (p >= s.from && p <= s.to) : (p <= s.from && p >= s.to);
        if (inside)
            s.entered = true;
        else if (s.entered)
            s.passed = true;
        keep = inside && !s.passed;
    }
    if (keep) {
        if (s.lost_pending)
            flags |= SAMPLE_SAMPLES_LOST_MASK;
        smp.seq = s.seq++;
        smp.gain_flags = flags;
        if (sample_fifo_push(&s.fifo, &smp)) {
            s.lost_pending = false;
            if (s.state == ACQ_SWEEP)
                s.window_samples++;
        } else {
            s.lost_pending = true;
        }
        g_od.acquisition.samples_produced++;
    }
    /* gain for the next conversion, switched between conversions */
    uint8_t next;
    if (g_od.gain.mode == 1) {
        next = g_od.gain.manual_stage;
    } else {
        autorange_cfg_t cfg = {g_od.gain.down_threshold, g_od.gain.up_threshold, sat};
        next = autorange_next(&cfg, s.stage, det);
    }
    if (next != s.stage)
        switch_gain(next, t_us);
}

unsigned acq_encode(const void *sample, can_frame_t out[], unsigned max)
{
    const sample_t *smp = sample;
    g_od.sample.sequence = smp->seq;
    g_od.sample.time_stamp = smp->t_us;
    od_set(ODE_SAMPLE_DETECTOR_RAW, smp->det);
    g_od.sample.gain_and_flags = smp->gain_flags;
    od_set(ODE_SAMPLE_REFERENCE_RAW, smp->ref);
    uint8_t pa = g_od.acquisition.position_axis;
    od_set(ODE_SAMPLE_LATCHED_POSITION, smp->pos[(pa >= 1 && pa <= 4) ? pa - 1 : 3]);
    for (unsigned i = 0; i < 4; i++)
        g_od.latched_positions[i] = smp->pos[i];
    unsigned n = 0;
    for (unsigned k = 0; k < pdo_stream_count() && n < max; k++)
        if (pdo_pack_stream(k, &out[n]))
            n++;
    return n;
}

bool acq_next_frame(can_frame_t *out)
{
    while (s.next_frame >= s.n_frames) {
        sample_t smp;
        if (!sample_fifo_pop(&s.fifo, &smp))
            return false;
        s.n_frames = acq_encode(&smp, s.frames, 4);
        s.next_frame = 0;
    }
    *out = s.frames[s.next_frame++];
    return true;
}

void acq_poll(uint32_t dt_us)
{
    g_od.acquisition.state = s.state;
    g_od.acquisition.fifo_overflows = s.fifo.dropped;
    g_od.acquisition.fifo_high_water_mark = s.fifo.high_water;
    g_od.gain.stage = s.stage;
    if (s.since_emcy_us < UINT32_MAX - dt_us)
        s.since_emcy_us += dt_us;
    /* one EMCY per burst of lost samples, at most ten per second */
    if (s.fifo.dropped != s.reported_drops && s.since_emcy_us >= 100000u) {
        uint32_t lost = s.fifo.dropped - s.reported_drops;
        uint8_t info[5] = {(uint8_t)lost, (uint8_t)(lost >> 8), (uint8_t)(lost >> 16), (uint8_t)(lost >> 24), 0};
        emcy_event(EMCY_FIFO_OVERFLOW, info);
        s.reported_drops = s.fifo.dropped;
        s.since_emcy_us = 0;
    }
}
