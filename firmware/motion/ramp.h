/* ramp.h -- trapezoidal motion of one stepper axis on a fixed step tick.
 *
 * A digital differential analyser: each tick adds the velocity (fixed point, below
 * one step per tick) to a continuous position and emits a step whenever its rounded
 * value changes.  So the emitted step count always equals the rounded continuous
 * position: a position move ends with exactly |target - start| steps, and a move cut
 * short by a stop ends wherever its steps actually went -- no step is lost or added.
 *
 * Units: positions in steps (increments); velocities in steps/s; accelerations in
 * steps/s^2; internally Q32 steps and Q48 steps per tick. */
#ifndef RAMP_H
#define RAMP_H

#include <stdbool.h>
#include <stdint.h>

/* Largest position a move may target, in steps. */
#define RAMP_TRAVEL_MAX ((int32_t)1 << 30)

typedef enum { RAMP_IDLE, RAMP_POSITION, RAMP_VELOCITY, RAMP_STOP } ramp_mode_t;

typedef struct {
    int32_t pos;          /* steps emitted, = round(p) */
    int64_t p;            /* continuous position, Q32 steps */
    uint64_t v;           /* speed, Q48 steps per tick */
    int8_t dir;           /* direction of the present motion, +1 or -1 */
    uint8_t mode;         /* ramp_mode_t */
    int64_t target;       /* Q32, position mode */
    int8_t want_dir;      /* velocity mode */
    uint64_t v_cmd;       /* Q48 commanded speed */
    uint64_t acc, dec;    /* Q48 per tick */
    uint32_t tick_hz;
} ramp_t;

void ramp_init(ramp_t *r, uint32_t tick_hz, int32_t pos);
/* Moves to target with peak speed v, acceleration acc and deceleration dec. */
void ramp_move_to(ramp_t *r, int32_t target, uint32_t v, uint32_t acc, uint32_t dec);
/* Runs at signed velocity v (0 stops) with the given acceleration/deceleration. */
void ramp_run_at(ramp_t *r, int32_t v, uint32_t acc, uint32_t dec);
/* Decelerates to standstill with dec. */
void ramp_stop(ramp_t *r, uint32_t dec);
/* Stops at once (driver disabled): keeps the steps emitted so far. */
void ramp_halt(ramp_t *r);
/* Redefines the coordinate of the present position (homing); only at standstill. */
void ramp_set_position(ramp_t *r, int32_t pos);
/* One tick: returns the step to emit, -1, 0 or +1. */
int ramp_tick(ramp_t *r);
bool ramp_idle(const ramp_t *r);
/* Signed velocity in steps/s. */
int32_t ramp_velocity(const ramp_t *r);
/* Distance in steps needed to stop from the present speed with deceleration dec. */
int32_t ramp_braking_distance(const ramp_t *r, uint32_t dec);

#endif
