/* stepper_timer.h -- the step tick on the Cortex-M SysTick. */
#ifndef STEPPER_TIMER_H
#define STEPPER_TIMER_H

#include <stdint.h>

void stepper_timer_init(uint32_t core_hz);

#endif
