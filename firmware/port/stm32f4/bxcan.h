/* bxcan.h -- CAN1 at 1 Mbit/s: three transmit mailboxes, receive FIFO 0,
 * error-passive and bus-off reporting, bus-off recovery on request. */
#ifndef BXCAN_H
#define BXCAN_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"

typedef enum {
    BXCAN_ABSENT,    /* the controller never acknowledged initialisation mode */
    BXCAN_DETACHED,  /* held in initialisation mode (off the bus) while SLCAN runs */
    BXCAN_SYNCING,   /* waiting for 11 recessive bits to join the bus */
    BXCAN_ONLINE,
} bxcan_state_t;

/* Configures CAN1 from the APB1 clock; false if the controller is absent. */
bool bxcan_init(uint32_t apb1_hz);
bxcan_state_t bxcan_state(void);
/* Main loop: joining the bus, error state changes (reported to the core). */
void bxcan_poll(void);
/* Into a free mailbox; false if none is free or the controller is off the bus. */
bool bxcan_send(const can_frame_t *f);
/* Starts the bus-off recovery (128 x 11 recessive bits, then error active). */
void bxcan_recover(void);
/* Takes the controller off the bus (pending mailboxes aborted) / back on it. */
void bxcan_detach(void);
void bxcan_attach(void);

#endif
