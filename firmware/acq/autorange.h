/* autorange.h -- choice of the amplifier's gain stage from the last conversion.
 *
 * Stages are one decade apart (0 = 1e3 V/A ... 7 = 1e10 V/A).  Above the down
 * threshold the stage drops by one (by two when saturated, where the overdrive is
 * unknown); below the up threshold it rises by as many decades as keep the expected
 * value under the down threshold.  The thresholds' ratio (> 10) is the hysteresis:
 * a value that just switched never satisfies the opposite condition.  Switches happen
 * only between conversions, and samples within the new stage's settling time are
 * flagged. */
#ifndef AUTORANGE_H
#define AUTORANGE_H

#include <stdbool.h>
#include <stdint.h>

#include "od_gen.h"

/* one per entry of the per-stage arrays 0x2121..0x2123 in the EDS */
#define GAIN_STAGES OD_GAIN_STAGE_COUNT

typedef struct {
    uint32_t down_threshold; /* |raw| above: less gain */
    uint32_t up_threshold;   /* |raw| below: more gain */
    uint32_t saturation;     /* |raw| at or above: saturated */
} autorange_cfg_t;

/* Stage for the next conversion, given the value converted at stage `stage`. */
uint8_t autorange_next(const autorange_cfg_t *cfg, uint8_t stage, int32_t raw);

#endif
