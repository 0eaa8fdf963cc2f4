/* adc_drdy.c -- hal_adc_start/stop and the data-ready interrupt.
 *
 * DRDY (active low) is an input-capture channel of TIM2, the device clock, so
 * the conversion's time stamp is the counter value latched by the edge itself,
 * not the time the interrupt ran.  The interrupt reads the frame and calls
 * app_on_conversion(); it runs at the step tick's priority, so the positions the
 * core latches cannot change between the edge's interrupt and the call. */
#include "adc_drdy.h"

#include "adc_clock.h"
#include "ads131m04.h"
#include "app.h"
#include "board.h"
#include "gpio.h"
#include "hal.h"
#include "irq.h"
#include "regs_tim.h"
#include "spi.h"
#include "vectors.h"

#define SPI_MAX_HZ 25000000u          /* ADS131M04 SCLK limit */
#define DRDY_FILTER 3u                /* IC3F: 8 timer clocks of a stable level */
#define DEFAULT_PERIOD_US 500u

static struct {
    adc_status_t st;
    uint32_t timer_hz;
    uint32_t decimation, count;
    uint32_t crc_reported, missed_reported; /* counts already passed to the core */
} s;

/* Stops the capture interrupt (main loop; the frame reads below need the SPI alone). */
static void capture_off(void) { TIM2->DIER &= ~TIM_DIER_CC3IE; }

/* SPI, CLKIN, ADC reset and identification, and the data-ready capture channel. */
void adc_init(const clock_info_t *clk)
{
    s.timer_hz = clk->apb2_timer_hz;
    spi_init(clk->apb2_hz, SPI_MAX_HZ);
    gpio_alternate(BOARD_ADC_DRDY_PORT, BOARD_ADC_DRDY_PIN, BOARD_ADC_DRDY_AF, GPIO_PULL_UP, GPIO_SPEED_LOW);
    adc_plan_t p = adc_clock_plan(DEFAULT_PERIOD_US, s.timer_hz);
    adc_clock_start(p.divider);
    s.st.present = ads_init();
    /* TIM2 channel 3: input capture of TI3 on the falling edge */
    TIM2->CCER &= ~TIM_CCER_CC3E;
    TIM2->CCMR2 = (TIM2->CCMR2 & ~0xFFu) | TIM_CCMR2_CC3S_TI3 | (DRDY_FILTER << TIM_CCMR2_IC3F_SHIFT);
    TIM2->CCER |= TIM_CCER_CC3P | TIM_CCER_CC3E;
    irq_enable(IRQ_TIM2, IRQ_PRIO_REALTIME);
}

/* Counters of the conversion path (also for a debugger). */
const adc_status_t *adc_status(void) { return &s.st; }

/* The part of `total` (a counter the interrupt advances) not yet reported, at most 65535. */
static uint16_t take_new(const uint32_t *total, uint32_t *reported)
{
    uint32_t d = *(const volatile uint32_t *)total - *reported;
    if (d > 0xFFFFu)
        d = 0xFFFFu;
    *reported += d;
    return (uint16_t)d;
}

/* Main loop, after app_init(): tells the core an absent ADC (while it lasts, so the core
 * raises it again after a reset) and the CRC errors and missed conversions since the
 * last call; the core turns them into EMCYs once the node is pre-operational. */
void adc_poll(void)
{
    if (!s.st.present)
        app_on_adc_fault(APP_ADC_ABSENT, 0);
    uint16_t n = take_new(&s.st.crc_errors, &s.crc_reported);
    if (n)
        app_on_adc_fault(APP_ADC_CRC_ERRORS, n);
    n = take_new(&s.st.missed, &s.missed_reported);
    if (n)
        app_on_adc_fault(APP_ADC_MISSED, n);
}

/* Plans the rate, sets CLKIN and OSR, and enables the data-ready interrupt. */
void hal_adc_start(uint32_t period_us)
{
    capture_off();
    adc_plan_t p = adc_clock_plan(period_us ? period_us : 1u, s.timer_hz);
    adc_clock_start(p.divider);
    if (s.st.present)
        ads_set_osr(p.osr_code);
    s.st.period_ns = p.period_ns;
    s.decimation = p.decimation;
    s.count = 0;
    TIM2->SR = ~(TIM_SR_CC3IF | TIM_SR_CC3OF);
    TIM2->DIER |= TIM_DIER_CC3IE;
}

/* Stops delivering conversions (the ADC keeps converting, unread). */
void hal_adc_stop(void) { capture_off(); }

/* TIM2 channel 3 capture: one conversion is ready. */
void TIM2_IRQHandler(void)
{
    uint32_t sr = TIM2->SR;
    if (!(sr & TIM_SR_CC3IF))
        return;
    uint32_t t_us = TIM2->CCR3; /* reading CCR3 clears CC3IF */
    if (sr & TIM_SR_CC3OF) {
        TIM2->SR = ~TIM_SR_CC3OF;
        s.st.missed++;
    }
    int32_t ch[4];
    if (!ads_read(ch)) {
        s.st.crc_errors++;
        return;
    }
    s.st.frames++;
    if (++s.count < s.decimation)
        return;
    s.count = 0;
    app_on_conversion(t_us, ch[BOARD_ADC_DET_CHANNEL], ch[BOARD_ADC_REF_CHANNEL]);
}
