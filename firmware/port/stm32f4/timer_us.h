/* timer_us.h -- the device clock: TIM2, 32 bits at 1 MHz (hal_time_us()).
 *
 * TIM2's kernel clock is measured against the core clock at start-up rather than
 * assumed: 84 MHz on the board (APB1 x 2), 1 GHz in QEMU's timer model.  The
 * prescaler then gives 1 MHz in both, so the same image keeps time in both. */
#ifndef TIMER_US_H
#define TIMER_US_H

#include <stdint.h>

/* Calibrates and starts the counter at 0; uses SysTick, so call it first. */
void timer_us_init(uint32_t core_hz);
/* Measured TIM2 kernel clock in Hz (to within 0.1 %). */
uint32_t timer_us_kernel_hz(void);
/* Busy-waits at least `us` microseconds. */
void timer_us_delay(uint32_t us);

#endif
