/* axis402.c -- CiA 402 drive state machine and operating modes of one axis. */
#include "axis402.h"

#include "emcy.h"
#include "hal.h"
#include "od.h"

#define MODE_PP 1
#define MODE_PV 3
#define MODE_HM 6

#define CW_NEW_SETPOINT 0x0010u
#define CW_CHANGE_IMMEDIATELY 0x0020u
#define CW_RELATIVE 0x0040u
#define CW_FAULT_RESET 0x0080u
#define CW_HALT 0x0100u

static axis_t *s_axes;
static unsigned s_count;

static od_axis_t *od_of(const axis_t *a) { return &g_od.axis[a->n]; }

bool axis_limits(const axis_t *a, int32_t *min, int32_t *max)
{
    const od_axis_t *o = od_of(a);
    *min = o->software_position_limit[0];
    *max = o->software_position_limit[1];
    return *min < *max;
}

static int32_t clip(axis_t *a, int64_t target)
{
    int32_t lo, hi;
    a->clipped = false;
    if (axis_limits(a, &lo, &hi)) {
        if (target < lo) {
            target = lo;
            a->clipped = true;
        } else if (target > hi) {
            target = hi;
            a->clipped = true;
        }
    }
    if (target > RAMP_TRAVEL_MAX)
        target = RAMP_TRAVEL_MAX;
    if (target < -RAMP_TRAVEL_MAX)
        target = -RAMP_TRAVEL_MAX;
    return (int32_t)target;
}

static uint32_t profile_velocity(const axis_t *a)
{
    const od_axis_t *o = od_of(a);
    return o->profile_velocity < o->max_profile_velocity ? o->profile_velocity : o->max_profile_velocity;
}

/* A limit switch that blocks motion in direction dir. */
static bool blocked(const axis_t *a, int dir)
{
    if (a->mode == MODE_HM)
        return false;
    return (dir > 0 && (a->switches & HAL_SW_POS_LIMIT)) || (dir < 0 && (a->switches & HAL_SW_NEG_LIMIT));
}

static void start_move(axis_t *a, int32_t target)
{
    const od_axis_t *o = od_of(a);
    a->demand = target;
    int dir = target > a->ramp.pos ? 1 : -1;
    if (target == a->ramp.pos || blocked(a, dir)) {
        a->pp_active = false;
        return;
    }
    uint32_t irq = hal_irq_save();
    ramp_move_to(&a->ramp, target, profile_velocity(a), o->profile_acceleration, o->profile_deceleration);
    hal_irq_restore(irq);
    a->pp_active = true;
}

static void stop(axis_t *a, uint32_t dec)
{
    uint32_t irq = hal_irq_save();
    ramp_stop(&a->ramp, dec);
    hal_irq_restore(irq);
}

static void start_velocity(axis_t *a)
{
    const od_axis_t *o = od_of(a);
    int32_t v = o->target_velocity;
    int32_t vmax = (int32_t)o->max_profile_velocity;
    if (v > vmax)
        v = vmax;
    if (v < -vmax)
        v = -vmax;
    if (blocked(a, v > 0 ? 1 : -1))
        v = 0;
    uint32_t irq = hal_irq_save();
    ramp_run_at(&a->ramp, v, o->profile_acceleration, o->profile_deceleration);
    hal_irq_restore(irq);
}

static bool powered(uint8_t st)
{
    return st == AX_SWITCHED_ON || st == AX_OPERATION_ENABLED || st == AX_QUICK_STOP || st == AX_FAULT_REACTION;
}

/* Leaves OPERATION ENABLED: motion decelerates on the quick-stop ramp. */
static void leave_operation(axis_t *a)
{
    if (homing_active(&a->hm))
        homing_interrupt(&a->hm, &a->ramp, od_of(a)->quick_stop_deceleration);
    stop(a, od_of(a)->quick_stop_deceleration);
    a->pp_active = false;
    a->sp_buffered = false;
    a->sp_ack = false;
}

static void enter_operation(axis_t *a)
{
    a->halted = (a->cw & CW_HALT) != 0;
    a->demand = a->ramp.pos;
    if (a->mode == MODE_PV && !a->halted)
        start_velocity(a);
}

static void quick_stop(axis_t *a)
{
    int16_t opt = od_of(a)->quick_stop_option_code;
    uint32_t dec = (opt == 1 || opt == 5) ? od_of(a)->profile_deceleration : od_of(a)->quick_stop_deceleration;
    if (homing_active(&a->hm))
        homing_interrupt(&a->hm, &a->ramp, dec);
    if (opt == 0) {
        uint32_t irq = hal_irq_save();
        ramp_halt(&a->ramp);
        hal_irq_restore(irq);
    } else {
        stop(a, dec);
    }
    a->pp_active = false;
    a->sp_buffered = false;
    a->state = AX_QUICK_STOP;
}

/* Device control: the controlword's state commands (CiA 402 transitions 2..16). */
static void device_control(axis_t *a, uint16_t cw, uint16_t prev)
{
    bool fault_reset = (cw & CW_FAULT_RESET) && !(prev & CW_FAULT_RESET);
    bool shutdown = (cw & 0x87u) == 0x06u;
    bool switch_on = (cw & 0x8Fu) == 0x07u;
    bool enable_op = (cw & 0x8Fu) == 0x0Fu;
    bool disable_voltage = (cw & 0x82u) == 0x00u;
    bool qs = (cw & 0x86u) == 0x02u;

    switch (a->state) {
    case AX_SWITCH_ON_DISABLED:
        if (shutdown)
            a->state = AX_READY;
        break;
    case AX_READY:
        if (switch_on)
            a->state = AX_SWITCHED_ON;
        else if (enable_op) {
            a->state = AX_OPERATION_ENABLED;
            enter_operation(a);
        } else if (disable_voltage || qs)
            a->state = AX_SWITCH_ON_DISABLED;
        break;
    case AX_SWITCHED_ON:
        if (enable_op) {
            a->state = AX_OPERATION_ENABLED;
            enter_operation(a);
        } else if (shutdown)
            a->state = AX_READY;
        else if (disable_voltage || qs)
            a->state = AX_SWITCH_ON_DISABLED;
        break;
    case AX_OPERATION_ENABLED:
        if (switch_on) {
            leave_operation(a);
            a->state = AX_SWITCHED_ON;
        } else if (shutdown) {
            leave_operation(a);
            a->state = AX_READY;
        } else if (disable_voltage) {
            leave_operation(a);
            a->state = AX_SWITCH_ON_DISABLED;
        } else if (qs) {
            quick_stop(a);
        }
        break;
    case AX_QUICK_STOP:
        if (disable_voltage)
            a->state = AX_SWITCH_ON_DISABLED;
        else if (enable_op && ramp_idle(&a->ramp)) {
            int16_t opt = od_of(a)->quick_stop_option_code;
            if (opt >= 5) {
                a->state = AX_OPERATION_ENABLED;
                enter_operation(a);
            }
        }
        break;
    case AX_FAULT:
        if (fault_reset) {
            a->state = AX_SWITCH_ON_DISABLED;
            a->fault_code = 0;
        }
        break;
    default: break;
    }
}

/* Operating-mode bits of the controlword in OPERATION ENABLED. */
static void mode_control(axis_t *a, uint16_t cw, uint16_t prev)
{
    if (a->state != AX_OPERATION_ENABLED)
        return;
    bool halt_on = (cw & CW_HALT) && !(prev & CW_HALT);
    bool halt_off = !(cw & CW_HALT) && (prev & CW_HALT);
    bool sp_rise = (cw & CW_NEW_SETPOINT) && !(prev & CW_NEW_SETPOINT);
    bool sp_fall = !(cw & CW_NEW_SETPOINT) && (prev & CW_NEW_SETPOINT);
    const od_axis_t *o = od_of(a);

    if (halt_on) {
        a->halted = true;
        if (homing_active(&a->hm))
            homing_interrupt(&a->hm, &a->ramp, o->profile_deceleration);
        else
            stop(a, o->profile_deceleration);
    } else if (halt_off) {
        a->halted = false;
        if (a->mode == MODE_PP && a->pp_active)
            start_move(a, a->demand);
        else if (a->mode == MODE_PV)
            start_velocity(a);
    }

    if (a->mode == MODE_PP) {
        if (sp_rise && !a->sp_ack) {
            int64_t t = (cw & CW_RELATIVE) ? (int64_t)a->demand + o->target_position : o->target_position;
            int32_t target = clip(a, t);
            a->sp_ack = true;
            if (!a->pp_active || (cw & CW_CHANGE_IMMEDIATELY)) {
                if (!a->halted)
                    start_move(a, target);
                else {
                    a->demand = target;
                    a->pp_active = true;
                }
            } else {
                a->sp_buffered = true;
                a->sp_next = target;
            }
        } else if (sp_fall && !a->sp_buffered) {
            a->sp_ack = false;
        }
    } else if (a->mode == MODE_HM) {
        if (sp_rise && !a->halted) {
            homing_params_t p = {o->homing_speeds[0], o->homing_speeds[1], o->homing_acceleration, o->home_offset, 0};
            const uint32_t inc = g_od.axis_scale[a->n].increments, deg = g_od.axis_scale[a->n].degrees;
            p.max_travel = (int32_t)((uint64_t)400u * inc / (deg ? deg : 1));
            uint32_t irq = hal_irq_save();
            homing_start(&a->hm, &a->ramp, o->homing_method, hal_axis_switches(a->n), &p);
            hal_irq_restore(irq);
            if (a->hm.phase == HM_DONE)
                a->homed = true;
        }
    }
}

static uint32_t on_controlword(uint16_t id, int64_t v)
{
    axis_t *a = &s_axes[(id - ODE_AXIS1_CONTROLWORD) / OD_AXIS_ENTRY_STRIDE];
    uint16_t cw = (uint16_t)v, prev = a->cw;
    a->cw = cw;
    device_control(a, cw, prev);
    mode_control(a, cw, prev);
    axis_poll(a);
    return 0;
}

static uint32_t on_mode(uint16_t id, int64_t v)
{
    axis_t *a = &s_axes[(id - ODE_AXIS1_MODES_OF_OPERATION) / OD_AXIS_ENTRY_STRIDE];
    if (v != MODE_PP && v != MODE_PV && v != MODE_HM)
        return SDO_ABORT_INVALID_VALUE; /* see 0x6502 */
    if (v == a->mode)
        return 0;
    if (!ramp_idle(&a->ramp) || homing_active(&a->hm))
        return SDO_ABORT_STATE; /* the axis is moving */
    a->mode = (int8_t)v;
    a->sp_ack = false;
    a->sp_buffered = false;
    a->pp_active = false;
    if (a->hm.phase != HM_IDLE && v != MODE_HM)
        a->hm.phase = HM_IDLE;
    od_of(a)->modes_of_operation_display = (int8_t)v;
    if (a->state == AX_OPERATION_ENABLED && v == MODE_PV && !a->halted)
        start_velocity(a);
    return 0;
}

static uint32_t on_target_velocity(uint16_t id, int64_t v)
{
    axis_t *a = &s_axes[(id - ODE_AXIS1_TARGET_VELOCITY) / OD_AXIS_ENTRY_STRIDE];
    od_of(a)->target_velocity = (int32_t)v; /* stored before the hook returns so it applies now */
    if (a->state == AX_OPERATION_ENABLED && a->mode == MODE_PV && !a->halted)
        start_velocity(a);
    return 0;
}

static uint32_t on_homing_method(uint16_t id, int64_t v)
{
    (void)id;
    return homing_supported((int8_t)v) ? 0 : SDO_ABORT_INVALID_VALUE;
}

static uint32_t on_limits(uint16_t id, int64_t v)
{
    (void)v;
    axis_t *a = &s_axes[(id - ODE_AXIS1_SOFTWARE_POSITION_LIMIT_1) / OD_AXIS_ENTRY_STRIDE];
    return ramp_idle(&a->ramp) ? 0 : SDO_ABORT_STATE;
}

static void on_read_actual(uint16_t id)
{
    unsigned n = (id - ODE_AXIS1_POSITION_ACTUAL_VALUE) / OD_AXIS_ENTRY_STRIDE;
    uint32_t irq = hal_irq_save();
    g_od.axis[n].position_actual_value = s_axes[n].ramp.pos;
    hal_irq_restore(irq);
}

static const od_hook_t k_cw_hook = {0, on_controlword};
static const od_hook_t k_mode_hook = {0, on_mode};
static const od_hook_t k_tv_hook = {0, on_target_velocity};
static const od_hook_t k_hm_hook = {0, on_homing_method};
static const od_hook_t k_lim_hook = {0, on_limits};
static const od_hook_t k_pos_hook = {on_read_actual, 0};

void axis_hooks_init(axis_t axes[], unsigned count)
{
    s_axes = axes;
    s_count = count;
    for (unsigned n = 0; n < count; n++) {
        od_set_hook(ODE_AXIS(n, CONTROLWORD), &k_cw_hook);
        od_set_hook(ODE_AXIS(n, MODES_OF_OPERATION), &k_mode_hook);
        od_set_hook(ODE_AXIS(n, TARGET_VELOCITY), &k_tv_hook);
        od_set_hook(ODE_AXIS(n, HOMING_METHOD), &k_hm_hook);
        od_set_hook(ODE_AXIS(n, SOFTWARE_POSITION_LIMIT_1), &k_lim_hook);
        od_set_hook(ODE_AXIS(n, SOFTWARE_POSITION_LIMIT_2), &k_lim_hook);
        od_set_hook(ODE_AXIS(n, POSITION_ACTUAL_VALUE), &k_pos_hook);
    }
}

void axis_init(axis_t *a, uint8_t n, uint32_t tick_hz)
{
    *a = (axis_t){0};
    a->n = n;
    ramp_init(&a->ramp, tick_hz, 0);
    a->mode = g_od.axis[n].modes_of_operation;
    g_od.axis[n].modes_of_operation_display = a->mode;
    a->state = AX_SWITCH_ON_DISABLED; /* NOT READY TO SWITCH ON passes at once: self-test is trivial */
    a->switches = hal_axis_switches(n);
    hal_axis_enable(n, false);
}

void axis_tick(axis_t *a)
{
    int step = ramp_tick(&a->ramp);
    if (step)
        hal_axis_step(a->n, step > 0);
    uint8_t sw = hal_axis_switches(a->n);
    a->switches = sw;
    if (homing_active(&a->hm)) {
        homing_tick(&a->hm, &a->ramp, sw, od_of(a)->homing_acceleration);
        return;
    }
    if (a->ramp.v == 0)
        return;
    uint8_t hit = 0;
    if (a->ramp.dir > 0 && (sw & HAL_SW_POS_LIMIT))
        hit = HAL_SW_POS_LIMIT;
    else if (a->ramp.dir < 0 && (sw & HAL_SW_NEG_LIMIT))
        hit = HAL_SW_NEG_LIMIT;
    if (hit && a->ramp.mode != RAMP_STOP) {
        ramp_stop(&a->ramp, od_of(a)->quick_stop_deceleration);
        a->limit_hit = hit;
    }
}

void axis_fault(axis_t *a, uint16_t code)
{
    if (a->state == AX_FAULT || a->state == AX_FAULT_REACTION)
        return;
    if (homing_active(&a->hm))
        homing_interrupt(&a->hm, &a->ramp, od_of(a)->quick_stop_deceleration);
    stop(a, od_of(a)->quick_stop_deceleration);
    a->pp_active = false;
    a->sp_buffered = false;
    a->sp_ack = false;
    a->fault_code = code;
    a->state = AX_FAULT_REACTION;
}

bool axis_busy(const axis_t *a) { return !ramp_idle(&a->ramp) || homing_active(&a->hm); }

bool axis_can_run_internal(const axis_t *a)
{
    return a->state == AX_OPERATION_ENABLED && a->mode == MODE_PP && ramp_idle(&a->ramp) && !a->halted;
}

void axis_internal_move(axis_t *a, int32_t target, uint32_t v, uint32_t acc, uint32_t dec)
{
    a->demand = target;
    od_of(a)->target_position = target;
    uint32_t irq = hal_irq_save();
    ramp_move_to(&a->ramp, target, v, acc, dec);
    hal_irq_restore(irq);
    a->pp_active = true;
}

void axis_internal_stop(axis_t *a) { stop(a, od_of(a)->quick_stop_deceleration); }

static uint16_t statusword(const axis_t *a)
{
    static const uint16_t base[] = {
        [AX_NOT_READY] = 0x0000, [AX_SWITCH_ON_DISABLED] = 0x0040, [AX_READY] = 0x0031,
        [AX_SWITCHED_ON] = 0x0033, [AX_OPERATION_ENABLED] = 0x0037, [AX_QUICK_STOP] = 0x0017,
        [AX_FAULT_REACTION] = 0x001F, [AX_FAULT] = 0x0008,
    };
    uint16_t sw = (uint16_t)(base[a->state] | 0x0200u); /* bit 9: remote */
    bool rest = ramp_idle(&a->ramp);
    if (a->switches & (HAL_SW_NEG_LIMIT | HAL_SW_POS_LIMIT))
        sw |= 0x0080u; /* warning */
    if (a->clipped || a->limit_reported)
        sw |= SW_INTERNAL_LIMIT;
    if (a->homed)
        sw |= SW_HOMED;
    switch (a->mode) {
    case MODE_PP:
        if (rest && !a->sp_buffered && (!a->pp_active || a->halted))
            sw |= SW_TARGET_REACHED;
        if (a->sp_ack)
            sw |= SW_BIT12;
        break;
    case MODE_PV:
        if ((rest && (a->halted || od_of(a)->target_velocity == 0)) ||
            (!rest && a->ramp.mode == RAMP_VELOCITY && a->ramp.v == a->ramp.v_cmd && a->ramp.dir == a->ramp.want_dir))
            sw |= SW_TARGET_REACHED;
        if (rest)
            sw |= SW_BIT12; /* speed = 0 */
        break;
    case MODE_HM:
        if (rest && (a->hm.phase == HM_DONE || a->hm.phase == HM_ERROR || a->hm.phase == HM_INTERRUPTED ||
                     a->hm.phase == HM_IDLE))
            sw |= SW_TARGET_REACHED;
        if (a->hm.phase == HM_DONE)
            sw |= SW_BIT12;
        if (a->hm.phase == HM_ERROR)
            sw |= SW_BIT13;
        break;
    default: break;
    }
    return sw;
}

void axis_poll(axis_t *a)
{
    od_axis_t *o = od_of(a);
    if (!axis_busy(a))
        a->switches = hal_axis_switches(a->n); /* at rest no step tick samples them */
    uint8_t sw = a->switches;
    /* homing sequence */
    if (homing_active(&a->hm)) {
        homing_params_t p = {o->homing_speeds[0], o->homing_speeds[1], o->homing_acceleration, o->home_offset,
                             a->hm.max_travel};
        uint32_t irq = hal_irq_save();
        homing_poll(&a->hm, &a->ramp, sw, &p);
        hal_irq_restore(irq);
        if (a->hm.phase == HM_DONE) {
            a->homed = true;
            a->demand = a->ramp.pos;
            emcy_clear((uint16_t)(EMCY_HOMING + a->n));
        } else if (a->hm.phase == HM_ERROR) {
            uint8_t info[5] = {(uint8_t)(a->n + 1), (uint8_t)o->homing_method, 0, 0, 0};
            emcy_raise((uint16_t)(EMCY_HOMING + a->n), info);
        }
    }
    /* limit switches */
    if (a->limit_hit && !a->limit_reported) {
        a->limit_reported = a->limit_hit;
        a->pp_active = false;
        a->sp_buffered = false;
        o->error_code = (uint16_t)(EMCY_LIMIT_SWITCH + a->n);
        uint8_t info[5] = {(uint8_t)(a->n + 1), a->limit_hit, 0, 0, 0};
        emcy_raise((uint16_t)(EMCY_LIMIT_SWITCH + a->n), info);
    }
    if (a->limit_reported && !(sw & a->limit_reported)) {
        emcy_clear((uint16_t)(EMCY_LIMIT_SWITCH + a->n));
        a->limit_reported = 0;
        a->limit_hit = 0;
        if (o->error_code == EMCY_LIMIT_SWITCH + a->n)
            o->error_code = 0;
    }
    bool rest = ramp_idle(&a->ramp);
    /* profile position: end of a move, buffered set-point */
    if (a->mode == MODE_PP && a->pp_active && rest && !a->halted) {
        if (a->ramp.pos == a->demand || a->limit_reported) {
            a->pp_active = false;
            if (a->sp_buffered) {
                a->sp_buffered = false;
                if (!(a->cw & CW_NEW_SETPOINT))
                    a->sp_ack = false;
                start_move(a, a->sp_next);
            }
        }
    }
    /* profile velocity: watch the software limits */
    if (a->mode == MODE_PV && a->state == AX_OPERATION_ENABLED && !rest && a->ramp.mode == RAMP_VELOCITY) {
        int32_t lo, hi;
        if (axis_limits(a, &lo, &hi)) {
            int32_t brake = ramp_braking_distance(&a->ramp, o->profile_deceleration) + 8;
            int32_t edge = a->ramp.dir > 0 ? hi : lo;
            int32_t left = (edge - a->ramp.pos) * a->ramp.dir;
            if (left <= brake) {
                uint32_t irq = hal_irq_save();
                ramp_move_to(&a->ramp, edge, (uint32_t)(a->ramp.dir * ramp_velocity(&a->ramp)) + 1,
                             o->profile_acceleration, o->profile_deceleration);
                hal_irq_restore(irq);
                a->clipped = true;
            }
        }
    }
    /* stops that complete a transition */
    if (rest) {
        if (a->state == AX_FAULT_REACTION) {
            a->state = AX_FAULT;
            o->error_code = a->fault_code;
        } else if (a->state == AX_QUICK_STOP) {
            int16_t opt = o->quick_stop_option_code;
            if (opt != 5 && opt != 6)
                a->state = AX_SWITCH_ON_DISABLED;
        }
    }
    /* driver enable follows the power state, once motion has stopped */
    bool want = powered(a->state) || !rest;
    if (want != a->driver_on) {
        a->driver_on = want;
        hal_axis_enable(a->n, want);
    }
    uint32_t irq = hal_irq_save();
    o->position_actual_value = a->ramp.pos;
    hal_irq_restore(irq);
    o->velocity_actual_value = ramp_velocity(&a->ramp);
    o->statusword = statusword(a);
}
