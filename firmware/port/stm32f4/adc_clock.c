/* adc_clock.c -- CLKIN on TIM1 channel 1 and the data-rate plan. */
#include "adc_clock.h"

#include "ads131m04.h"
#include "board.h"
#include "gpio.h"
#include "regs_rcc.h"
#include "regs_tim.h"

#define CLKIN_MAX_HZ 8200000u  /* ADS131M04 high-resolution mode limit */
#define CLKIN_MIN_HZ 1000000u
#define DECIMATION_MAX 64u
#define TOLERANCE_PPM 5000u    /* 0.5 %: the time stamps are exact, the rate need not be */

/* Prefers no decimation and the largest OSR (each conversion averages longer; a
 * discarded conversion averages nothing) among plans within TOLERANCE_PPM of the
 * request; falls back to the nearest plan if none is. */
adc_plan_t adc_clock_plan(uint32_t period_us, uint32_t timer_hz)
{
    uint64_t want = (uint64_t)period_us * timer_hz / 1000000u; /* in timer clocks */
    uint64_t tolerance = want * TOLERANCE_PPM / 1000000u;
    uint32_t n_min = (timer_hz + CLKIN_MAX_HZ - 1u) / CLKIN_MAX_HZ, n_max = timer_hz / CLKIN_MIN_HZ;
    adc_plan_t best = {0, n_min, 1, 0};
    uint64_t best_err = UINT64_MAX;
    for (uint32_t d = 1; d <= DECIMATION_MAX; d++)
        for (int code = ADS_OSR_CODES - 1; code >= 0; code--) {
            uint64_t unit = 2ull * k_ads_osr[code] * d;
            uint64_t n = (want + unit / 2u) / unit;
            if (n < n_min)
                n = n_min;
            if (n > n_max)
                n = n_max;
            uint64_t got = n * unit, err = got > want ? got - want : want - got;
            adc_plan_t plan = {(uint8_t)code, (uint32_t)n, d, (uint32_t)(got * 1000000000ull / timer_hz)};
            if (err <= tolerance)
                return plan;
            if (err < best_err) {
                best_err = err;
                best = plan;
            }
        }
    return best;
}

/* Runs TIM1 channel 1 as a 50 % PWM at timer_hz / divider: the ADC's CLKIN. */
void adc_clock_start(uint32_t divider)
{
    RCC->APB2ENR |= RCC_APB2ENR_TIM1EN;
    (void)RCC->APB2ENR;
    gpio_alternate(BOARD_ADC_CLKIN_PORT, BOARD_ADC_CLKIN_PIN, BOARD_ADC_CLKIN_AF, GPIO_PULL_NONE,
                   GPIO_SPEED_VERY_HIGH);
    TIM1->CR1 = 0;
    TIM1->PSC = 0;
    TIM1->ARR = divider - 1u;
    TIM1->CCR1 = divider / 2u;
    TIM1->CCMR1 = TIM_CCMR1_OC1M_PWM1 | TIM_CCMR1_OC1PE;
    TIM1->CCER = TIM_CCER_CC1E;
    TIM1->BDTR = TIM_BDTR_MOE;
    TIM1->EGR = TIM_EGR_UG;
    TIM1->CR1 = TIM_CR1_ARPE | TIM_CR1_CEN;
}
