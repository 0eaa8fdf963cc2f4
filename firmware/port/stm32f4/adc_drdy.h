/* adc_drdy.h -- acquisition: data-ready captured by TIM2 channel 3, the frame
 * read over SPI, app_on_conversion() with the captured time. */
#ifndef ADC_DRDY_H
#define ADC_DRDY_H

#include <stdbool.h>
#include <stdint.h>

#include "clock.h"

typedef struct {
    bool present;          /* an ADS131M04 answered at start-up */
    uint32_t frames;       /* conversions read */
    uint32_t crc_errors;   /* frames dropped for a wrong CRC */
    uint32_t missed;       /* data-ready edges captured over an unread one */
    uint32_t period_ns;    /* conversion period of the running plan */
} adc_status_t;

void adc_init(const clock_info_t *clk);
const adc_status_t *adc_status(void);
/* Main loop: reports ADC absence and new CRC errors / missed conversions to the core. */
void adc_poll(void);

#endif
