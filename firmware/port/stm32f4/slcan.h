/* slcan.h -- the LAWICEL (SLCAN) protocol on the USART link.
 *
 * The board acts as its own CAN adapter: a host (python-can's "slcan" interface,
 * slcand, CANable tools) opens the channel and exchanges the node's frames as
 * ASCII lines.  Supported: O (open), L (open listen-only), C (close), S8 (the
 * bus's 1 Mbit/s; other S0..S9 and sxxyy are refused), t/T/r/R (send; extended
 * and remote frames are accepted and ignored, as the bxCAN filter ignores them),
 * V (version), N (serial number), F (status flags), Z0/Z1 (time stamps).  Every
 * command is answered with CR, or BEL if refused; t and T with z/Z CR.  An empty
 * line is no command and gets no answer. */
#ifndef SLCAN_H
#define SLCAN_H

#include <stdbool.h>

#include "can_frame.h"

/* What the channel reports to the link that chooses the node's bus; the protocol
 * itself knows nothing of that choice. */
typedef struct {
    void (*host_frame)(const can_frame_t *f); /* a frame from the host, for the node */
    void (*opened)(void);                     /* O or L: a host opened the channel */
    void (*closed)(void);                     /* C: the host closed it */
} slcan_events_t;

/* Channel closed; `events` is kept and must outlive the link. */
void slcan_init(const slcan_events_t *events);
/* Main loop: parses received lines, reports lost bytes and completed frames. */
void slcan_poll(void);
/* Queues one of the node's frames for the host; false if the link is full. */
bool slcan_send(const can_frame_t *f);
bool slcan_is_open(void);

#endif
