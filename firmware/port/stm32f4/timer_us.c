/* timer_us.c -- TIM2 as the 32-bit microsecond device clock. */
#include "timer_us.h"

#include "hal.h"
#include "regs_core.h"
#include "regs_rcc.h"
#include "regs_tim.h"

#define CALIBRATION_US 10000u /* +-1 us of read skew is 0.01 %, well inside the MHz rounding */

static uint32_t s_kernel_hz;

/* TIM2 count at the instant SysTick reads *systick: the mean of two reads around it. */
static uint32_t sandwich(uint32_t *systick)
{
    uint32_t a = TIM2->CNT;
    *systick = SYSTICK->VAL;
    uint32_t b = TIM2->CNT;
    return a + (b - a) / 2u;
}

/* TIM2 ticks during CALIBRATION_US of core clock, counted by SysTick. */
static uint32_t measure(uint32_t core_hz)
{
    uint32_t window = (core_hz / 1000000u) * CALIBRATION_US, s0, s1;
    SYSTICK->CTRL = 0;
    SYSTICK->LOAD = SYSTICK_MAX;
    SYSTICK->VAL = 0;
    SYSTICK->CTRL = SYSTICK_CTRL_CLKSOURCE_CPU | SYSTICK_CTRL_ENABLE;
    uint32_t t0 = sandwich(&s0), t1;
    do
        t1 = sandwich(&s1);
    while (((s0 - s1) & SYSTICK_MAX) < window);
    SYSTICK->CTRL = 0;
    /* scale the count to exactly `window` core cycles */
    return (uint32_t)((uint64_t)(t1 - t0) * window / ((s0 - s1) & SYSTICK_MAX));
}

/* Starts TIM2 at 1 MHz from its measured kernel clock. */
void timer_us_init(uint32_t core_hz)
{
    RCC->APB1ENR |= RCC_APB1ENR_TIM2EN;
    (void)RCC->APB1ENR;
    TIM2->CR1 = 0;
    TIM2->PSC = 0;
    TIM2->ARR = 0xFFFFFFFFu;
    TIM2->EGR = TIM_EGR_UG;
    TIM2->CR1 = TIM_CR1_CEN;
    uint32_t ticks = measure(core_hz);
    /* kernel clock in whole MHz; a counter that did not run keeps the board's 84 MHz */
    uint32_t mhz = (ticks + CALIBRATION_US / 2u) / CALIBRATION_US;
    if (mhz == 0)
        mhz = core_hz / 2000000u;
    s_kernel_hz = mhz * 1000000u;
    TIM2->CR1 = 0;
    TIM2->PSC = mhz - 1u;
    TIM2->EGR = TIM_EGR_UG; /* loads the prescaler, counter to 0 */
    TIM2->SR = 0;
    TIM2->CR1 = TIM_CR1_CEN;
}

/* The measured TIM2 kernel clock. */
uint32_t timer_us_kernel_hz(void) { return s_kernel_hz; }

/* Free-running microseconds since start-up; wraps after 2^32 us. */
uint32_t hal_time_us(void) { return TIM2->CNT; }

/* Busy-waits at least `us` microseconds on the device clock. */
void timer_us_delay(uint32_t us)
{
    uint32_t t0 = TIM2->CNT;
    while (TIM2->CNT - t0 < us) {
    }
}
