/* sweep.c -- run-up, acquisition window, run-out. */
#include "sweep.h"

#include "acq.h"
#include "nmt.h"
#include "od.h"

static struct {
    axis_t *axes;
    uint8_t n;
    int32_t pre, post;
} s;

bool sweep_active(void)
{
    uint8_t st = g_od.sweep.state;
    return st >= SWEEP_RUN_UP && st <= SWEEP_RUN_OUT;
}

/* Every change of state passes here, so the acquisition is held exactly while the
 * sweep is active. */
static void set_state(uint8_t st)
{
    g_od.sweep.state = st;
    g_od.sweep.samples = acq_window_samples();
    if (sweep_active())
        acq_claim();
    else
        acq_release();
}

/* Run-up distance to reach v with acceleration acc, plus 5 ms at speed and a few steps. */
static int32_t run_up(uint32_t v, uint32_t acc)
{
    uint64_t d = ((uint64_t)v * v) / (2u * (uint64_t)acc) + v / 200u + 16u;
    return d > RAMP_TRAVEL_MAX / 2 ? RAMP_TRAVEL_MAX / 2 : (int32_t)d;
}

static uint32_t start(void)
{
    uint8_t n = (uint8_t)(g_od.sweep.axis - 1);
    axis_t *a = &s.axes[n];
    const od_axis_t *o = &g_od.axis[n];
    int32_t from = g_od.sweep.start_position, to = g_od.sweep.end_position;
    uint32_t v = g_od.sweep.velocity;
    if (nmt_state() != NMT_OPERATIONAL || acq_running() || !axis_can_run_internal(a))
        return SDO_ABORT_STATE;
    if (from == to)
        return SDO_ABORT_INVALID_VALUE;
    if (v > o->max_profile_velocity)
        return SDO_ABORT_VALUE_HIGH;
    int32_t dir = to > from ? 1 : -1;
    int32_t r = run_up(v, o->profile_acceleration);
    int64_t pre = (int64_t)from - dir * r, post = (int64_t)to + dir * r;
    int32_t lo, hi;
    if (axis_limits(a, &lo, &hi) && (pre < lo || pre > hi || post < lo || post > hi))
        return SDO_ABORT_INVALID_VALUE; /* the run-up or run-out leaves the software limits */
    if (pre < -RAMP_TRAVEL_MAX || pre > RAMP_TRAVEL_MAX || post < -RAMP_TRAVEL_MAX || post > RAMP_TRAVEL_MAX)
        return SDO_ABORT_INVALID_VALUE;
    s.n = n;
    s.pre = (int32_t)pre;
    s.post = (int32_t)post;
    g_od.sweep.counter++;
    g_od.acquisition.position_axis = (uint8_t)(n + 1);
    axis_internal_move(a, s.pre, o->max_profile_velocity, o->profile_acceleration, o->profile_deceleration);
    set_state(SWEEP_RUN_UP);
    g_od.sweep.samples = 0;
    return 0;
}

static uint32_t on_control(uint16_t id, int64_t v)
{
    (void)id;
    if (v == 1) {
        if (sweep_active())
            return SDO_ABORT_STATE;
        return start();
    }
    sweep_abort();
    return 0;
}

static uint32_t on_setup(uint16_t id, int64_t v)
{
    (void)id;
    (void)v;
    return sweep_active() ? SDO_ABORT_STATE : 0; /* parameters are fixed while sweeping */
}

static const od_hook_t k_control = {0, on_control};
static const od_hook_t k_setup = {0, on_setup};

void sweep_init(axis_t axes[])
{
    s.axes = axes;
    od_set_hook(ODE_SWEEP_CONTROL, &k_control);
    od_set_hook(ODE_SWEEP_AXIS, &k_setup);
    od_set_hook(ODE_SWEEP_START_POSITION, &k_setup);
    od_set_hook(ODE_SWEEP_END_POSITION, &k_setup);
    od_set_hook(ODE_SWEEP_VELOCITY, &k_setup);
}

void sweep_abort(void)
{
    if (!sweep_active())
        return;
    acq_stop();
    axis_internal_stop(&s.axes[s.n]);
    s.axes[s.n].pp_active = false;
    set_state(SWEEP_ABORTED);
}

void sweep_poll(void)
{
    if (!sweep_active())
        return;
    axis_t *a = &s.axes[s.n];
    const od_axis_t *o = &g_od.axis[s.n];
    if (a->state != AX_OPERATION_ENABLED || a->limit_reported || a->halted || nmt_state() != NMT_OPERATIONAL) {
        sweep_abort();
        return;
    }
    bool rest = ramp_idle(&a->ramp);
    switch (g_od.sweep.state) {
    case SWEEP_RUN_UP:
        if (rest && a->ramp.pos == s.pre) {
            acq_start_window(s.n, g_od.sweep.start_position, g_od.sweep.end_position);
            axis_internal_move(a, s.post, g_od.sweep.velocity, o->profile_acceleration, o->profile_acceleration);
            set_state(SWEEP_ACCELERATING);
        }
        break;
    case SWEEP_ACCELERATING:
        if (acq_window_entered())
            set_state(SWEEP_ACQUIRING);
        break;
    case SWEEP_ACQUIRING:
        if (acq_window_passed()) {
            acq_stop();
            set_state(SWEEP_RUN_OUT);
        }
        break;
    case SWEEP_RUN_OUT:
        if (rest && acq_pending() == 0) {
            a->pp_active = false;
            set_state(SWEEP_DONE);
        }
        break;
    default: break;
    }
}
