/* sweep.h -- a detector (or sample) sweep: a move whose constant-velocity part is
 * where acquisition runs.  The host asks for "axis from start to end at v, sampling
 * at the acquisition rate"; the firmware runs up far enough before start to be at
 * speed there, converts all the way, keeps the samples between start and end, and
 * runs out beyond end.  State in 0x2140:06 (TPDO 4 reports every change). */
#ifndef SWEEP_H
#define SWEEP_H

#include <stdbool.h>

#include "axis402.h"

typedef enum {
    SWEEP_IDLE = 0,
    SWEEP_RUN_UP = 1,
    SWEEP_ACCELERATING = 2,
    SWEEP_ACQUIRING = 3,
    SWEEP_RUN_OUT = 4,
    SWEEP_DONE = 5,
    SWEEP_ABORTED = 6,
} sweep_state_t;

void sweep_init(axis_t axes[]);
void sweep_poll(void);
bool sweep_active(void);
/* Stops a sweep in progress (fault, heartbeat loss, host abort). */
void sweep_abort(void);

#endif
