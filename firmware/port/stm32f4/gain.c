/* gain.c -- transimpedance stage select (hal_gain_select): three lines to the
 * amplifier's 8:1 feedback multiplexer, changed together by one BSRR write so no
 * intermediate stage is ever selected. */
#include "board.h"
#include "hal.h"

/* Selects transimpedance stage 0..7. */
void hal_gain_select(uint8_t stage)
{
    uint32_t code = stage & 7u;
    BOARD_GAIN_PORT->BSRR = (code << BOARD_GAIN_SHIFT) | ((~code & 7u) << (BOARD_GAIN_SHIFT + 16u));
}
