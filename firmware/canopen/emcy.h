/* emcy.h -- emergency producer with error register (0x1001) and history (0x1003).
 *
 * An error is raised once when its condition appears and cleared when it goes; the
 * error register is the union of the classes of the active errors, and when the last
 * one clears an "error reset" EMCY (code 0x0000) is sent. */
#ifndef EMCY_H
#define EMCY_H

#include <stdint.h>

/* error codes used by the firmware */
#define EMCY_HEARTBEAT 0x8130u     /* host heartbeat lost */
#define EMCY_CAN_OVERRUN 0x8110u   /* received frames lost */
#define EMCY_CAN_PASSIVE 0x8120u   /* controller error passive */
#define EMCY_BUS_OFF_RECOVERED 0x8140u
#define EMCY_PDO_LENGTH 0x8210u    /* RPDO shorter than its mapping */
#define EMCY_ADC_ABSENT 0x5010u    /* device hardware: the ADC did not answer at start-up */
#define EMCY_ADC_CRC 0x5020u       /* device hardware: ADC frames dropped for a wrong CRC */
#define EMCY_ADC_MISSED 0x5030u    /* device hardware: ADC conversions not read in time */
#define EMCY_INTERLOCK 0x9000u     /* external error: safety interlock opened */
#define EMCY_LIMIT_SWITCH 0xFF10u  /* + axis index 0..3 */
#define EMCY_HOMING 0xFF20u        /* + axis index 0..3 */
#define EMCY_FIFO_OVERFLOW 0xFF30u /* samples lost between conversion and CAN */

void emcy_init(uint8_t node_id);
/* Raises error `code` (no-op while it is already active); info: 5 manufacturer bytes. */
void emcy_raise(uint16_t code, const uint8_t info[5]);
/* Sends a one-off EMCY for an event that has no lasting condition (e.g. lost samples). */
void emcy_event(uint16_t code, const uint8_t info[5]);
void emcy_clear(uint16_t code);
int emcy_active(uint16_t code);
/* Sends queued EMCY frames once their inhibit time (0x1015) allows. */
void emcy_process(uint32_t dt_us);

#endif
