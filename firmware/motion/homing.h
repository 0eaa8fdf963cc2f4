/* homing.h -- CiA 402 homing methods on the rig's switches.
 *
 * 17/18 negative/positive limit switch; 19/20 home switch active on the positive
 * side of the home edge (final approach negative/positive); 21/22 home switch
 * active on the negative side (final approach positive/negative); 35/37 current
 * position.  The home edge is approached last at the slow "search for zero" speed
 * and latched at the step where the switch changed; that position then gets the
 * value of the home offset (0x607C).  The home position is the boundary step of the
 * switch's active region (its last active step), whichever way the edge is crossed;
 * homing ends with the axis standing there, at the home offset. */
#ifndef HOMING_H
#define HOMING_H

#include <stdbool.h>
#include <stdint.h>

#include "ramp.h"

typedef enum { HM_IDLE, HM_SEEK, HM_BACK, HM_FINAL, HM_RETURN, HM_DONE, HM_ERROR, HM_INTERRUPTED } homing_phase_t;

typedef struct {
    uint8_t phase;          /* homing_phase_t */
    uint8_t mask;           /* HAL_SW_* bit that defines the edge */
    uint8_t start_state;    /* switch state on the side the final approach starts from */
    int8_t final_dir;
    bool moving;            /* a phase's motion is under way */
    volatile bool edge;     /* set by the step tick when the switch changed */
    volatile int32_t edge_pos;
    uint8_t last_sw;
    int32_t phase_start;
    int32_t max_travel;
} homing_t;

typedef struct {
    uint32_t fast, slow, acc;
    int32_t home_offset;
    int32_t max_travel;     /* steps a phase may run without finding its edge */
} homing_params_t;

/* Starts method `method`; false if the method is not supported (the caller rejects it). */
bool homing_supported(int8_t method);
void homing_start(homing_t *h, ramp_t *r, int8_t method, uint8_t switches, const homing_params_t *p);
/* Step-tick part: latches the edge and starts braking at once. */
void homing_tick(homing_t *h, ramp_t *r, uint8_t switches, uint32_t acc);
/* Main-loop part: sequences the phases. */
void homing_poll(homing_t *h, ramp_t *r, uint8_t switches, const homing_params_t *p);
void homing_interrupt(homing_t *h, ramp_t *r, uint32_t dec);
bool homing_active(const homing_t *h);

#endif
