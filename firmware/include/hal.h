/* hal.h -- the only boundary between the portable firmware core and a board.
 *
 * A port (port/sil for the simulator, port/stm32f4 for the board) implements the
 * functions declared here and calls the app_* entry points of app/app.h from its
 * interrupts and main loop.  The core never includes a port header.
 *
 * Conventions: axes are numbered 0..3 here (axis n of CiA 402 is hal axis n-1);
 * times are microseconds of the free-running device clock; ADC values are signed
 * 24-bit counts sign-extended to 32 bits.
 */
#ifndef HAL_H
#define HAL_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"

/* --- time ------------------------------------------------------------------- */
/* Free-running 32-bit microsecond counter; wraps after 2^32 us. */
uint32_t hal_time_us(void);

/* The main loop has timed work due in delay_us that no interrupt will bring (a change
 * held back by an inhibit time).  A board whose main loop spins ignores this; a
 * simulated board must not stop its clock before then.  Periodic housekeeping such as
 * the heartbeat is not announced: a simulator may freeze time while only that remains. */
void hal_request_wakeup(uint32_t delay_us);

/* --- critical sections (the step and conversion interrupts vs. the main loop) - */
uint32_t hal_irq_save(void);
void hal_irq_restore(uint32_t state);

/* --- step generation ---------------------------------------------------------- */
/* While enabled, the port calls app_step_tick() at `hz` from a timer interrupt. */
void hal_step_timer_start(uint32_t hz);
void hal_step_timer_stop(void);
/* Driver enable output of one axis. */
void hal_axis_enable(uint8_t axis, bool on);
/* One step pulse; the port sets the direction output first. */
void hal_axis_step(uint8_t axis, bool forward);

/* Switch inputs of one axis, HAL_SW_* bits, 1 = active. */
#define HAL_SW_HOME 0x01u
#define HAL_SW_NEG_LIMIT 0x02u
#define HAL_SW_POS_LIMIT 0x04u
uint8_t hal_axis_switches(uint8_t axis);

/* --- acquisition ---------------------------------------------------------------- */
/* Starts simultaneous conversions of detector and reference every period_us; on each
 * data-ready edge the port captures the time and calls app_on_conversion(). */
void hal_adc_start(uint32_t period_us);
void hal_adc_stop(void);
/* Transimpedance stage 0..7 of the detector amplifier (0 = lowest gain). */
void hal_gain_select(uint8_t stage);

/* --- shutter and safety inputs ---------------------------------------------------- */
void hal_shutter(bool open);
bool hal_interlock_closed(void);
bool hal_lamp_ready(void);

/* --- CAN ------------------------------------------------------------------------- */
/* Queues a frame in a free transmit mailbox; false if none is free.  The port calls
 * app_on_can_tx_done() when a mailbox frees and app_on_can_rx() per received frame. */
bool hal_can_send(const can_frame_t *frame);
/* Restarts a controller that went bus-off (after the 128 x 11 recessive bits). */
void hal_can_recover(void);

#endif
