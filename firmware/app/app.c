/* app.c -- ties the services together: frame dispatch, main loop, resets, faults. */
#include "app.h"

#include <string.h>

#include "acq.h"
#include "axis402.h"
#include "can_tx.h"
#include "emcy.h"
#include "hal.h"
#include "heartbeat.h"
#include "io.h"
#include "nmt.h"
#include "od.h"
#include "pdo.h"
#include "sdo_server.h"
#include "sweep.h"

#define RX_QUEUE_LEN 32u
#define ADC_EMCY_INTERVAL_US 1000000u /* at most one EMCY per ADC error kind per second */
#define ADC_COUNTED_KINDS 2u          /* APP_ADC_CRC_ERRORS, APP_ADC_MISSED */

/* An ADC error the port counts: reported as it arrives, sent as rate-limited EMCYs. */
typedef struct {
    volatile uint32_t unsent; /* errors not yet in an EMCY */
    volatile uint32_t total;  /* errors since the last reset (0x2125) */
    uint32_t since_us;        /* time since this kind's last EMCY */
} adc_errors_t;

static struct {
    uint8_t node_id;
    axis_t axes[OD_AXIS_COUNT];
    can_frame_t rx[RX_QUEUE_LEN];
    volatile unsigned rx_head, rx_tail;
    volatile uint32_t rx_overruns;
    uint32_t rx_overruns_reported;
    volatile uint8_t can_condition;
    uint8_t can_condition_seen;
    bool step_timer_on;
    bool initialised;
    unsigned tx_overflow_base;
    volatile bool adc_absent;
    adc_errors_t adc_errors[ADC_COUNTED_KINDS];
} s;

static void on_nmt_change(nmt_state_t from, nmt_state_t to)
{
    if (to == NMT_OPERATIONAL)
        pdo_on_operational();
    if (from == NMT_OPERATIONAL && to != NMT_OPERATIONAL) {
        /* samples travel only in OPERATIONAL */
        sweep_abort();
        acq_stop();
    }
}

/* Host heartbeat lost: quick-stop every axis, stop acquiring, close the shutter. */
static void on_heartbeat_lost(uint8_t host)
{
    for (unsigned n = 0; n < OD_AXIS_COUNT; n++)
        axis_fault(&s.axes[n], EMCY_HEARTBEAT);
    sweep_abort();
    acq_stop();
    io_close_shutter();
    g_od.fault_counters.heartbeat_losses++;
    uint8_t info[5] = {host, 0, 0, 0, 0};
    emcy_raise(EMCY_HEARTBEAT, info);
}

static void on_read_time(uint16_t id)
{
    (void)id;
    g_od.device_time = hal_time_us();
}

static const od_hook_t k_time_hook = {on_read_time, 0};

/* 0x2150:05 = 1 zeroes the fault counters. */
static uint32_t on_clear_counters(uint16_t id, int64_t v)
{
    (void)id;
    (void)v;
    g_od.fault_counters.heartbeat_losses = 0;
    g_od.fault_counters.can_receive_overruns = 0;
    g_od.fault_counters.can_transmit_queue_overflows = 0;
    g_od.fault_counters.bus_off_events = 0;
    s.rx_overruns = s.rx_overruns_reported = 0;
    s.tx_overflow_base = can_tx_overflows();
    return 0;
}

static const od_hook_t k_clear_hook = {0, on_clear_counters};

/* Communication part of a reset: 0x1000..0x1FFF to defaults, services restarted. */
static void init_comm(void)
{
    od_load_defaults(0x1000, 0x1FFF, s.node_id);
    can_tx_flush();
    emcy_init(s.node_id);
    sdo_init(s.node_id);
    hb_init(s.node_id, on_heartbeat_lost);
    pdo_init(s.node_id);
    nmt_init(s.node_id, on_nmt_change);
    can_tx_set_stream(acq_next_frame);
}

/* Application part: every other object to defaults, axes and acquisition at rest. */
static void init_app(void)
{
    hal_step_timer_stop();
    s.step_timer_on = false;
    hal_adc_stop();
    od_clear_hooks();
    od_load_defaults(0x2000, 0xFFFF, s.node_id);
    uint32_t tick = g_od.device_info.step_tick_frequency;
    for (uint8_t n = 0; n < OD_AXIS_COUNT; n++)
        axis_init(&s.axes[n], n, tick);
    axis_hooks_init(s.axes, OD_AXIS_COUNT);
    acq_init(s.axes);
    sweep_init(s.axes);
    io_init();
    od_set_hook(ODE_DEVICE_TIME, &k_time_hook);
    od_set_hook(ODE_FAULT_COUNTERS_CLEAR, &k_clear_hook);
}

void app_init(uint8_t node_id)
{
    memset(&s, 0, sizeof s);
    s.node_id = node_id;
    for (unsigned k = 0; k < ADC_COUNTED_KINDS; k++)
        s.adc_errors[k].since_us = ADC_EMCY_INTERVAL_US; /* the first error goes out at once */
    can_tx_init();
    init_app();
    init_comm();
    s.initialised = true;
    nmt_boot();
    hb_restart();
    can_tx_pump();
}

static void dispatch(const can_frame_t *f)
{
    nmt_state_t st = nmt_state();
    if (f->id == 0x000) {
        nmt_on_frame(f);
        return;
    }
    if (f->id > 0x700 && f->id <= 0x77F) {
        hb_on_frame(f, hal_time_us());
        return;
    }
    if (st == NMT_STOPPED)
        return;
    if (f->id == 0x600u + s.node_id) {
        sdo_on_frame(f);
        return;
    }
    pdo_on_frame(f);
}

static void handle_reset(void)
{
    nmt_reset_t r = nmt_take_reset();
    if (r == NMT_RESET_NONE)
        return;
    if (r == NMT_RESET_NODE) {
        app_init(s.node_id);
        return;
    }
    uint32_t irq = hal_irq_save();
    s.rx_tail = s.rx_head;
    hal_irq_restore(irq);
    init_comm();
    nmt_boot();
    hb_restart();
}

static void can_conditions(void)
{
    uint8_t c = s.can_condition;
    if (c != s.can_condition_seen) {
        uint8_t was = s.can_condition_seen;
        s.can_condition_seen = c;
        if (c == APP_CAN_ERROR_PASSIVE)
            emcy_raise(EMCY_CAN_PASSIVE, 0);
        else if (c == APP_CAN_BUS_OFF) {
            g_od.fault_counters.bus_off_events++;
            hal_can_recover();
        } else if (c == APP_CAN_ERROR_ACTIVE) {
            emcy_clear(EMCY_CAN_PASSIVE);
            if (was == APP_CAN_BUS_OFF)
                emcy_event(EMCY_BUS_OFF_RECOVERED, 0);
        }
    }
    if (s.rx_overruns != s.rx_overruns_reported) {
        s.rx_overruns_reported = s.rx_overruns;
        g_od.fault_counters.can_receive_overruns = (uint16_t)s.rx_overruns;
        emcy_event(EMCY_CAN_OVERRUN, 0);
    }
}

/* ADC absent: a lasting error, raised again after a reset that cleared it.  CRC errors
 * and missed conversions: one EMCY on the first, then at most one per second per kind,
 * carrying the number since the previous one (u32), so a noisy line cannot flood the bus. */
static void adc_faults(uint32_t dt_us)
{
    if (s.adc_absent && !emcy_active(EMCY_ADC_ABSENT))
        emcy_raise(EMCY_ADC_ABSENT, 0);
    g_od.adc_status.present = !s.adc_absent;
    g_od.adc_status.crc_errors = s.adc_errors[0].total;
    g_od.adc_status.missed_conversions = s.adc_errors[1].total;
    static const uint16_t k_codes[ADC_COUNTED_KINDS] = {EMCY_ADC_CRC, EMCY_ADC_MISSED};
    for (unsigned k = 0; k < ADC_COUNTED_KINDS; k++) {
        adc_errors_t *e = &s.adc_errors[k];
        if (e->since_us < UINT32_MAX - dt_us)
            e->since_us += dt_us;
        if (e->unsent == 0 || e->since_us < ADC_EMCY_INTERVAL_US)
            continue;
        uint32_t irq = hal_irq_save();
        uint32_t n = e->unsent;
        e->unsent = 0;
        hal_irq_restore(irq);
        uint8_t info[5] = {(uint8_t)n, (uint8_t)(n >> 8), (uint8_t)(n >> 16), (uint8_t)(n >> 24), 0};
        emcy_event(k_codes[k], info);
        e->since_us = 0;
    }
}

void app_process(uint32_t dt_us)
{
    if (!s.initialised)
        return;
    handle_reset();
    while (s.rx_tail != s.rx_head) {
        can_frame_t f = s.rx[s.rx_tail % RX_QUEUE_LEN];
        s.rx_tail++;
        dispatch(&f);
        handle_reset();
    }
    uint32_t now = hal_time_us();
    can_conditions();
    hb_process(dt_us, now);
    if (emcy_active(EMCY_HEARTBEAT) && hb_consumer_alive())
        emcy_clear(EMCY_HEARTBEAT); /* the host is back; the axes stay in FAULT until reset */
    sdo_process(dt_us);
    for (unsigned n = 0; n < OD_AXIS_COUNT; n++) {
        axis_poll(&s.axes[n]);
        od_set((uint16_t)(ODE_AXIS_INPUTS_AXIS_1_SWITCHES + n), s.axes[n].switches);
    }
    sweep_poll();
    acq_poll(dt_us);
    io_poll();
    adc_faults(dt_us);
    g_od.fault_counters.can_transmit_queue_overflows = (uint16_t)(can_tx_overflows() - s.tx_overflow_base);
    emcy_process(dt_us);
    pdo_process(dt_us);
    can_tx_pump();
    bool busy = false;
    for (unsigned n = 0; n < OD_AXIS_COUNT; n++)
        busy |= axis_busy(&s.axes[n]);
    if (busy && !s.step_timer_on) {
        hal_step_timer_start(g_od.device_info.step_tick_frequency);
        s.step_timer_on = true;
    } else if (!busy && s.step_timer_on) {
        hal_step_timer_stop();
        s.step_timer_on = false;
    }
}

void app_step_tick(void)
{
    for (unsigned n = 0; n < OD_AXIS_COUNT; n++)
        axis_tick(&s.axes[n]);
}

void app_on_conversion(uint32_t t_us, int32_t det, int32_t ref) { acq_on_conversion(t_us, det, ref); }

void app_on_can_rx(const can_frame_t *f)
{
    if (s.rx_head - s.rx_tail >= RX_QUEUE_LEN) {
        s.rx_overruns++;
        return;
    }
    s.rx[s.rx_head % RX_QUEUE_LEN] = *f;
    s.rx_head++;
}

void app_on_can_tx_done(void) {}

void app_on_can_error(uint8_t condition)
{
    if (condition == APP_CAN_RX_OVERRUN)
        s.rx_overruns++;
    else
        s.can_condition = condition;
}

void app_on_adc_fault(uint8_t kind, uint16_t count)
{
    if (kind == APP_ADC_ABSENT) {
        s.adc_absent = true;
        return;
    }
    if (kind != APP_ADC_CRC_ERRORS && kind != APP_ADC_MISSED)
        return;
    adc_errors_t *e = &s.adc_errors[kind == APP_ADC_CRC_ERRORS ? 0 : 1];
    uint32_t irq = hal_irq_save();
    uint32_t n = e->unsent + count;
    e->unsent = n < e->unsent ? UINT32_MAX : n;
    n = e->total + count;
    e->total = n < e->total ? UINT32_MAX : n;
    hal_irq_restore(irq);
}
