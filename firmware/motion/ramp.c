/* ramp.c -- DDA trapezoid generator (see ramp.h for the invariant it keeps). */
#include "ramp.h"

#define Q48 281474976710656.0
/* Slowest speed of a final approach: 1/1024 step per tick keeps the last fraction of
 * a step from taking forever when the deceleration is tiny. */
#define V_FLOOR ((uint64_t)1 << 38)
/* Positions stay within +-2^30 steps so that Q32 arithmetic never overflows. */
#define TRAVEL_Q32 ((int64_t)1 << 62)

/* steps/s -> Q48 steps per tick */
static uint64_t speed_q48(uint32_t v, uint32_t hz)
{
    uint64_t num = (uint64_t)v << 32;
    return ((num / hz) << 16) + (((num % hz) << 16) / hz);
}

/* steps/s^2 -> Q48 steps per tick^2 */
static uint64_t accel_q48(uint32_t a, uint32_t hz)
{
    uint64_t q40 = ((uint64_t)a << 40) / ((uint64_t)hz * hz);
    uint64_t q = q40 << 8;
    return q ? q : 1;
}

/* steps -> Q32 (a multiplication: shifting a negative value left is undefined in C) */
static int64_t q32(int32_t steps) { return (int64_t)steps * ((int64_t)1 << 32); }

static int32_t round_q32(int64_t p) { return (int32_t)((p + ((int64_t)1 << 31)) >> 32); }

void ramp_init(ramp_t *r, uint32_t tick_hz, int32_t pos)
{
    *r = (ramp_t){0};
    r->tick_hz = tick_hz ? tick_hz : 1;
    r->pos = pos;
    r->p = q32(pos);
    r->dir = 1;
    r->mode = RAMP_IDLE;
}

void ramp_move_to(ramp_t *r, int32_t target, uint32_t v, uint32_t acc, uint32_t dec)
{
    if (target > RAMP_TRAVEL_MAX)
        target = RAMP_TRAVEL_MAX;
    if (target < -RAMP_TRAVEL_MAX)
        target = -RAMP_TRAVEL_MAX;
    r->target = q32(target);
    r->v_cmd = speed_q48(v, r->tick_hz);
    r->acc = accel_q48(acc, r->tick_hz);
    r->dec = accel_q48(dec, r->tick_hz);
    r->mode = RAMP_POSITION;
}

void ramp_run_at(ramp_t *r, int32_t v, uint32_t acc, uint32_t dec)
{
    r->want_dir = v < 0 ? -1 : 1;
    r->v_cmd = speed_q48((uint32_t)(v < 0 ? -(int64_t)v : v), r->tick_hz);
    r->acc = accel_q48(acc, r->tick_hz);
    r->dec = accel_q48(dec, r->tick_hz);
    r->mode = RAMP_VELOCITY;
}

void ramp_stop(ramp_t *r, uint32_t dec)
{
    if (r->mode == RAMP_IDLE)
        return;
    r->dec = accel_q48(dec, r->tick_hz);
    r->mode = RAMP_STOP;
}

void ramp_halt(ramp_t *r)
{
    r->v = 0;
    r->mode = RAMP_IDLE;
}

void ramp_set_position(ramp_t *r, int32_t pos)
{
    int64_t frac = r->p - q32(r->pos); /* keep the sub-step remainder */
    r->pos = pos;
    r->p = q32(pos) + frac;
}

bool ramp_idle(const ramp_t *r) { return r->mode == RAMP_IDLE && r->v == 0; }

int32_t ramp_velocity(const ramp_t *r)
{
    double v = (double)r->v / Q48 * r->tick_hz;
    return (int32_t)(r->dir * (v + 0.5));
}

int32_t ramp_braking_distance(const ramp_t *r, uint32_t dec)
{
    double vs = (double)r->v / Q48;                        /* steps per tick */
    double ds = (double)accel_q48(dec, r->tick_hz) / Q48;  /* steps per tick^2 */
    return (int32_t)(vs * vs / (2.0 * ds) + vs + 1.0);
}

static uint64_t slower(uint64_t v, uint64_t by) { return v > by ? v - by : 0; }

/* a * b as a 128-bit value (hi, lo), from 32-bit halves: portable C, no __int128. */
static void mul_64x64(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    uint64_t a0 = (uint32_t)a, a1 = a >> 32, b0 = (uint32_t)b, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    *lo = (mid << 32) | (uint32_t)p00;
}

/* Whether the distance left after this tick, d - v, is within the braking distance
 * v^2 / (2 dec): (d * 2^16 - v) * 2 dec <= v^2 in Q48, evaluated exactly.  This runs
 * in the step interrupt; integer arithmetic keeps it to a few dozen instructions
 * where the same test in double costs about a thousand on an FPU without doubles. */
static bool within_braking_distance(int64_t d_q32, uint64_t v, uint64_t dec)
{
    uint64_t lo = (uint64_t)d_q32 << 16, hi = (uint64_t)d_q32 >> 48; /* d in Q48, 79 bits */
    if (hi == 0 && lo <= v)
        return true; /* the target is within this tick's step */
    uint64_t a_hi = hi - (lo < v), a_lo = lo - v, m = dec << 1;
    uint64_t p_hi, p_lo, q_hi, q_lo, v2_hi, v2_lo;
    mul_64x64(a_lo, m, &p_hi, &p_lo);
    mul_64x64(a_hi, m, &q_hi, &q_lo);
    uint64_t sum_hi = p_hi + q_lo;
    if (q_hi || sum_hi < p_hi)
        return false; /* the product exceeds 2^128 > v^2 */
    mul_64x64(v, v, &v2_hi, &v2_lo);
    return sum_hi < v2_hi || (sum_hi == v2_hi && p_lo <= v2_lo);
}

/* One tick's acceleration or deceleration toward the commanded speed, never past it. */
static void approach_commanded_speed(ramp_t *r)
{
    if (r->v < r->v_cmd) {
        r->v += r->acc;
        if (r->v > r->v_cmd)
            r->v = r->v_cmd;
    } else if (r->v > r->v_cmd) {
        uint64_t v = slower(r->v, r->dec);
        r->v = v > r->v_cmd ? v : r->v_cmd;
    }
}

/* Speed for the next tick of a position move. */
static void position_speed(ramp_t *r)
{
    if (r->v == 0) {
        if (r->target == r->p) {
            r->mode = RAMP_IDLE;
            return;
        }
        r->dir = r->target > r->p ? 1 : -1;
    }
    int64_t d = (r->target - r->p) * r->dir; /* Q32 distance ahead; <= 0: target behind */
    if (d <= 0) {
        r->v = slower(r->v, r->dec); /* stop, then turn round */
        return;
    }
    uint64_t floor = r->v_cmd < V_FLOOR ? r->v_cmd : V_FLOOR;
    if (within_braking_distance(d, r->v, r->dec)) {
        uint64_t v = slower(r->v, r->dec);
        r->v = v > floor ? v : floor;
    } else {
        approach_commanded_speed(r);
    }
    if (r->v == 0)
        r->v = floor ? floor : 1;
}

static void velocity_speed(ramp_t *r)
{
    if (r->v == 0)
        r->dir = r->want_dir;
    bool at_end = (r->dir > 0 && r->p >= TRAVEL_Q32) || (r->dir < 0 && r->p <= -TRAVEL_Q32);
    if (at_end || r->dir != r->want_dir)
        r->v = slower(r->v, r->dec);
    else
        approach_commanded_speed(r);
}

int ramp_tick(ramp_t *r)
{
    switch (r->mode) {
    case RAMP_IDLE: return 0;
    case RAMP_POSITION: position_speed(r); break;
    case RAMP_VELOCITY: velocity_speed(r); break;
    case RAMP_STOP:
        r->v = slower(r->v, r->dec);
        if (r->v == 0) {
            r->mode = RAMP_IDLE;
            return 0;
        }
        break;
    }
    if (r->mode == RAMP_IDLE)
        return 0;
    int64_t step = (int64_t)(r->v >> 16); /* Q32 */
    if (r->mode == RAMP_POSITION) {
        int64_t d = (r->target - r->p) * r->dir;
        if (d > 0 && step >= d) { /* arrival: land exactly on the target */
            r->p = r->target;
            r->v = 0;
            r->mode = RAMP_IDLE;
        } else {
            r->p += r->dir * step;
        }
    } else {
        r->p += r->dir * step;
    }
    int32_t want = round_q32(r->p);
    if (want == r->pos)
        return 0;
    int s = want > r->pos ? 1 : -1;
    r->pos += s;
    return s;
}
