/* axis402.h -- one CiA 402 logical device (drive) per stepper axis.
 *
 * The state machine follows the controlword and is reported in the statusword
 * exactly as CiA 402 defines them, so that a generic master (python canopen's
 * BaseNode402) can drive it.  Modes: 1 profile position (absolute/relative,
 * single set-point buffer, change immediately, halt), 3 profile velocity, 6 homing.
 * Software position limits clip targets; limit switches stop motion toward them
 * (EMCY 0xFF10 + axis) and leave motion away from them free.
 *
 * Statusword bit 14 (manufacturer specific) is set once the axis has been homed. */
#ifndef AXIS402_H
#define AXIS402_H

#include <stdbool.h>
#include <stdint.h>

#include "homing.h"
#include "ramp.h"

typedef enum {
    AX_NOT_READY,
    AX_SWITCH_ON_DISABLED,
    AX_READY,
    AX_SWITCHED_ON,
    AX_OPERATION_ENABLED,
    AX_QUICK_STOP,
    AX_FAULT_REACTION,
    AX_FAULT,
} axis_state_t;

#define SW_TARGET_REACHED 0x0400u
#define SW_INTERNAL_LIMIT 0x0800u
#define SW_BIT12 0x1000u
#define SW_BIT13 0x2000u
#define SW_HOMED 0x4000u

typedef struct {
    uint8_t n;               /* 0..3 */
    uint8_t state;           /* axis_state_t */
    ramp_t ramp;
    uint16_t cw;
    int8_t mode;             /* active mode of operation */
    bool sp_ack;             /* profile position: set-point acknowledge */
    bool sp_buffered;
    int32_t sp_next;
    int32_t demand;          /* last target given to the ramp */
    bool pp_active;          /* a profile-position or internal move is under way */
    bool clipped;            /* target clipped by the software limits */
    bool halted;
    bool homed;
    bool driver_on;
    volatile uint8_t limit_hit;   /* HAL_SW_* limit the step tick stopped on */
    uint8_t limit_reported;
    uint8_t switches;
    uint16_t fault_code;
    homing_t hm;
} axis_t;

void axis_init(axis_t *a, uint8_t n, uint32_t tick_hz);
/* Registers the dictionary hooks of all axes (controlword, modes, targets). */
void axis_hooks_init(axis_t axes[], unsigned count);
/* Step-tick interrupt: advances the ramp, emits the step, watches the switches. */
void axis_tick(axis_t *a);
/* Main loop: sequencing, limits, statusword and actual values in the dictionary. */
void axis_poll(axis_t *a);
/* Fault reaction (quick stop, then FAULT) with error code `code`. */
void axis_fault(axis_t *a, uint16_t code);
/* true while the axis needs the step tick. */
bool axis_busy(const axis_t *a);

/* Internal moves for the sweep: allowed in OPERATION ENABLED, profile position mode. */
bool axis_can_run_internal(const axis_t *a);
void axis_internal_move(axis_t *a, int32_t target, uint32_t v, uint32_t acc, uint32_t dec);
void axis_internal_stop(axis_t *a);
/* Software limits of the axis, if enabled (min < max). */
bool axis_limits(const axis_t *a, int32_t *min, int32_t *max);

#endif
