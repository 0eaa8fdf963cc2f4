/* adc_clock.h -- the ADC's modulator clock and the choice of its data rate.
 *
 * The ADS131M04 converts at f_CLKIN / (2 OSR).  CLKIN comes from TIM1 channel 1
 * (f_timer / N, 1..8 MHz), so a requested period is met by choosing OSR, N and a
 * decimation D (conversions kept 1 in D, for rates below ~31 Hz):
 *   period = D * 2 * OSR * N / f_timer. */
#ifndef ADC_CLOCK_H
#define ADC_CLOCK_H

#include <stdint.h>

typedef struct {
    uint8_t osr_code;      /* index into k_ads_osr */
    uint32_t divider;      /* N: timer clocks per CLKIN period */
    uint32_t decimation;   /* D */
    uint32_t period_ns;    /* the period the plan gives */
} adc_plan_t;

/* The plan for period_us: smallest D, then largest OSR, within 0.5 %; else the nearest. */
adc_plan_t adc_clock_plan(uint32_t period_us, uint32_t timer_hz);
/* Starts CLKIN at timer_hz / divider on PA8. */
void adc_clock_start(uint32_t divider);

#endif
