/* shutter.c -- shutter and interlock (hal_shutter, hal_interlock_closed,
 * hal_lamp_ready).
 *
 * The core closes the shutter and raises EMCY 0x9000 when it sees the interlock
 * open; this port does not wait for that: the interlock's edge interrupt drives
 * the shutter closed at once, and hal_shutter() never opens it while the loop is
 * open.  (The hardware also breaks the shutter supply through the loop; see
 * docs/hardware.md.) */
#include "shutter.h"

#include "board.h"
#include "exti.h"
#include "gpio.h"
#include "hal.h"

/* Interlock edge: an opening loop closes the shutter immediately. */
static void on_interlock_edge(void)
{
    if (!hal_interlock_closed())
        gpio_write(BOARD_SHUTTER_PORT, BOARD_SHUTTER_PIN, false);
}

/* Attaches the interlock input to its EXTI line. */
void shutter_init(void) { exti_attach(BOARD_INTERLOCK_PORT, BOARD_INTERLOCK_PIN, on_interlock_edge); }

/* Drives the shutter; opening is refused while the interlock loop is open. */
void hal_shutter(bool open)
{
    uint32_t irq = hal_irq_save(); /* no interlock edge between the test and the write */
    gpio_write(BOARD_SHUTTER_PORT, BOARD_SHUTTER_PIN, open && hal_interlock_closed());
    hal_irq_restore(irq);
}

/* The loop pulls the input to ground while every contact in it is closed. */
bool hal_interlock_closed(void) { return !gpio_read(BOARD_INTERLOCK_PORT, BOARD_INTERLOCK_PIN); }

/* The lamp supply's open-collector "ready" output pulls the input low. */
bool hal_lamp_ready(void) { return !gpio_read(BOARD_LAMP_READY_PORT, BOARD_LAMP_READY_PIN); }
