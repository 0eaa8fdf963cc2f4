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

void can_link_init(bool can_present)
{
    s.can_present = can_present;
    s.uart = !can_present;
}

bool hal_can_send(const can_frame_t *frame) { return s.uart ? slcan_send(frame) : bxcan_send(frame); }

void hal_can_recover(void)
{
    if (!s.uart)
        bxcan_recover();
}

void can_link_deliver(const can_frame_t *f)
{
    uint32_t irq = hal_irq_save(); /* one producer at a time for the core's receive queue */
    app_on_can_rx(f);
    hal_irq_restore(irq);
}

void can_link_uart_opened(void)
{
    if (s.can_present)
        bxcan_detach();
    s.uart = true;
}

void can_link_uart_closed(void)
{
    if (!s.can_present)
        return;
    s.uart = false;
    bxcan_attach();
}
