/* autorange.c -- gain-stage decision (see autorange.h). */
#include "autorange.h"

uint8_t autorange_next(const autorange_cfg_t *cfg, uint8_t stage, int32_t raw)
{
    uint32_t mag = raw < 0 ? (uint32_t)(-(int64_t)raw) : (uint32_t)raw;
    if (mag >= cfg->saturation)
        return stage >= 2 ? (uint8_t)(stage - 2) : 0;
    if (mag > cfg->down_threshold)
        return stage >= 1 ? (uint8_t)(stage - 1) : 0;
    if (mag < cfg->up_threshold && stage < GAIN_STAGES - 1) {
        /* rise while ten times the value stays below the down threshold */
        uint64_t expect = mag;
        uint8_t s = stage;
        while (s < GAIN_STAGES - 1 && expect * 10u <= cfg->down_threshold) {
            expect *= 10u;
            s++;
            if (expect >= cfg->up_threshold)
                break;
        }
        return s;
    }
    return stage;
}
