/* can_tx.h -- transmit scheduling between the CANopen services and the controller.
 *
 * Service frames (EMCY, SDO responses, heartbeat, state PDOs) go into a priority
 * queue; the sample stream is pulled from its source only when no service frame is
 * waiting, so a bulk stream never delays an emergency or an SDO answer by more than
 * the frames already in the controller's mailboxes. */
#ifndef CAN_TX_H
#define CAN_TX_H

#include <stdbool.h>

#include "can_frame.h"

#define CAN_TX_QUEUE_LEN 24u

typedef bool (*can_tx_source_t)(can_frame_t *out);

void can_tx_init(void);
/* Queues a service frame; false (and counted) when the queue is full. */
bool can_tx_send(const can_frame_t *frame);
/* Free places in the service queue. */
unsigned can_tx_space(void);
/* Sets the pull source of the sample stream (NULL: none). */
void can_tx_set_stream(can_tx_source_t source);
/* Moves frames into free controller mailboxes: service frames first, by identifier. */
void can_tx_pump(void);
/* Drops everything queued (communication reset). */
void can_tx_flush(void);
/* Service frames refused because the queue was full. */
unsigned can_tx_overflows(void);

#endif
