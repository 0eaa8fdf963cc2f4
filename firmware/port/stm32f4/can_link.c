/* can_link.c -- hal_can_send / hal_can_recover onto bxCAN or SLCAN (can_link.h). */
#include "can_link.h"

#include "app.h"
#include "bxcan.h"
#include "hal.h"
#include "slcan.h"

static struct {
    bool can_present;
    volatile bool uart;   /* the UART carries the frames */
} s;

/* Starts on CAN when a controller answered, else on the SLCAN UART. */
void can_link_init(bool can_present)
{
    s.can_present = can_present;
    s.uart = !can_present;
}

/* Hands a frame to whichever link carries the node now. */
bool hal_can_send(const can_frame_t *frame) { return s.uart ? slcan_send(frame) : bxcan_send(frame); }

/* Bus-off recovery: meaningful for the bxCAN only. */
void hal_can_recover(void)
{
    if (!s.uart)
        bxcan_recover();
}

/* Passes a frame from the SLCAN host to the core under the CAN interrupts' mask, as a
 * CAN receive interrupt would. */
static void uart_host_frame(const can_frame_t *f)
{
    uint32_t irq = hal_irq_save(); /* one producer at a time for the core's receive queue */
    app_on_can_rx(f);
    hal_irq_restore(irq);
}

/* The SLCAN channel opened: the UART becomes the node's bus. */
static void uart_opened(void)
{
    if (s.can_present)
        bxcan_detach();
    s.uart = true;
}

/* The SLCAN channel closed: back to the CAN bus, if there is one. */
static void uart_closed(void)
{
    if (!s.can_present)
        return;
    s.uart = false;
    bxcan_attach();
}

const slcan_events_t can_link_slcan_events = {
    .host_frame = uart_host_frame,
    .opened = uart_opened,
    .closed = uart_closed,
};
