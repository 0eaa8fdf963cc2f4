/* stepper_timer.c -- the step tick (hal_step_timer_start/stop) on SysTick.
 *
 * SysTick interrupts at twice the tick rate: the first half calls app_step_tick()
 * (which raises STEP pins), the second half lowers them.  SysTick rather than a
 * TIMx update interrupt, because it is the periodic timer that both the silicon
 * and QEMU 7.2 implement correctly (QEMU's TIM2..5 schedule their update
 * interrupt from the current time added twice), so one image runs in both.  At
 * 168 MHz and 50 kHz the reload is exactly 1680 cycles: no drift, no jitter but
 * the interrupt latency. */
#include "stepper_timer.h"

#include <stdbool.h>

#include "app.h"
#include "hal.h"
#include "irq.h"
#include "regs_core.h"
#include "stepper_io.h"
#include "vectors.h"

#define SCB_ICSR_PENDSTCLR (1u << 25)

static struct {
    uint32_t core_hz;
    uint32_t hz;
    bool running;
    volatile bool second_half;
} s;

/* Remembers the core clock; SysTick stopped, at the real-time priority. */
void stepper_timer_init(uint32_t core_hz)
{
    s.core_hz = core_hz;
    SYSTICK->CTRL = 0;
    irq_set_systick_prio(IRQ_PRIO_REALTIME);
}

/* SysTick at twice `hz`: step tick and pulse end alternate. */
void hal_step_timer_start(uint32_t hz)
{
    if (s.running && s.hz == hz)
        return;
    s.hz = hz ? hz : 1u;
    uint32_t load = s.core_hz / (2u * s.hz);
    if (load > SYSTICK_MAX + 1u)
        load = SYSTICK_MAX + 1u;
    SYSTICK->CTRL = 0;
    SYSTICK->LOAD = load - 1u;
    SYSTICK->VAL = 0;
    s.second_half = false;
    s.running = true;
    SYSTICK->CTRL = SYSTICK_CTRL_CLKSOURCE_CPU | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE;
}

/* Stops SysTick, drops a pending tick and ends any STEP pulse. */
void hal_step_timer_stop(void)
{
    SYSTICK->CTRL = 0;
    SCB->ICSR = SCB_ICSR_PENDSTCLR;
    s.running = false;
    stepper_io_lower_steps();
}

/* SysTick exception: step tick, then the end of its pulses half a period later. */
void SysTick_Handler(void)
{
    bool second = s.second_half;
    s.second_half = !second;
    if (second)
        stepper_io_lower_steps();
    else
        app_step_tick();
}
