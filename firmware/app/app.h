/* app.h -- the firmware's entry points, called by a port (port/sil, port/stm32f4).
 *
 * app_init() once at power-on; app_process() from the main loop, told how much
 * time passed (like CANopenNode's process(time_difference_us)), so the same code runs
 * from a hardware timer or from a simulator's virtual clock; the others from the
 * corresponding interrupts. */
#ifndef APP_H
#define APP_H

#include <stdint.h>

#include "can_frame.h"

/* CAN controller conditions a port reports */
#define APP_CAN_ERROR_ACTIVE 0u   /* back to normal */
#define APP_CAN_ERROR_PASSIVE 1u
#define APP_CAN_BUS_OFF 2u
#define APP_CAN_RX_OVERRUN 3u

/* ADC faults a port reports (app_on_adc_fault) */
#define APP_ADC_ABSENT 0u     /* the converter did not answer; count unused */
#define APP_ADC_CRC_ERRORS 1u /* count: frames dropped for a wrong CRC since the last call */
#define APP_ADC_MISSED 2u     /* count: conversions lost (data-ready over an unread one) */

void app_init(uint8_t node_id);
void app_process(uint32_t dt_us);
/* Step-timer interrupt at the step tick frequency (0x2000:03). */
void app_step_tick(void);
/* Conversion data-ready interrupt: time captured at the edge and both channels. */
void app_on_conversion(uint32_t t_us, int32_t det, int32_t ref);
void app_on_can_rx(const can_frame_t *frame);
void app_on_can_tx_done(void);
void app_on_can_error(uint8_t condition);
/* An ADC fault (APP_ADC_*), from the main loop or an interrupt.  ABSENT is a condition
 * the port reports while it lasts (calling it again is harmless; after any reset the
 * core raises it anew); the counts become rate-limited EMCYs in app_process(). */
void app_on_adc_fault(uint8_t kind, uint16_t count);

#endif
