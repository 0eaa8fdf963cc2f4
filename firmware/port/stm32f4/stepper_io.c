/* stepper_io.c -- STEP, DIR and enable outputs (hal.h), pins in board.h.
 *
 * A STEP pulse rises in the step tick and falls half a tick later (10 us at
 * 50 kHz), so high and low times both meet the A4988 / DRV8825 / TMC22xx minima
 * (1, 1.9 and 0.1 us).  When the direction changes, DIR is written first and
 * the pulse waits 2 us for the drivers' DIR set-up time (DRV8825: 650 ns). */
#include "stepper_io.h"

#include "board.h"
#include "gpio.h"
#include "hal.h"
#include "timer_us.h"

#define DIR_SETUP_US 2u

static uint8_t s_dir;                /* DIR outputs as driven, bit n = axis n forward */
static volatile uint32_t s_raised;   /* STEP pins high since the last lowering */

/* Driver enable of one axis (the drivers' nEN input is active low). */
void hal_axis_enable(uint8_t axis, bool on)
{
    gpio_write(BOARD_EN_PORT, BOARD_EN_PIN(axis & 3u), !on); /* nEN: low enables */
}

/* Called from the step tick only: one pulse, DIR first when it changes. */
void hal_axis_step(uint8_t axis, bool forward)
{
    axis &= 3u;
    uint8_t bit = (uint8_t)(1u << axis);
    if (((s_dir & bit) != 0) != forward) {
        s_dir ^= bit;
        gpio_write(BOARD_DIR_PORT, BOARD_DIR_PIN(axis), forward);
        timer_us_delay(DIR_SETUP_US);
    }
    uint32_t pin = 1u << BOARD_STEP_PIN(axis);
    BOARD_STEP_PORT->BSRR = pin;
    s_raised |= pin;
}

/* Ends the STEP pulses raised in the previous half tick. */
void stepper_io_lower_steps(void)
{
    uint32_t raised = s_raised;
    if (raised) {
        BOARD_STEP_PORT->BSRR = raised << 16;
        s_raised = 0;
    }
}
