/* can_link.h -- which link carries the node's CAN frames: the bxCAN controller
 * or the SLCAN UART.
 *
 * While the SLCAN channel is open the UART is the node's bus and the bxCAN is
 * held off the bus (frames in its mailboxes are dropped); when it closes the node
 * returns to CAN.  Without a bxCAN (QEMU has none) the UART is the only link,
 * and the node's frames wait in its queue until a host opens the channel. */
#ifndef CAN_LINK_H
#define CAN_LINK_H

#include <stdbool.h>

#include "slcan.h"

void can_link_init(bool can_present);
/* What the SLCAN channel tells the link (for slcan_init). */
extern const slcan_events_t can_link_slcan_events;

#endif
