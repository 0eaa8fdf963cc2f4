/* heartbeat.h -- heartbeat producer (0x1017) and consumer of the host (0x1016). */
#ifndef HEARTBEAT_H
#define HEARTBEAT_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"

/* Called once when the consumed heartbeat times out, with the producer's node-ID. */
typedef void (*hb_lost_cb_t)(uint8_t node_id);

void hb_init(uint8_t node_id, hb_lost_cb_t on_lost);
/* Restarts the producer timer (after boot-up or a state change). */
void hb_restart(void);
/* A heartbeat or boot-up frame of another node (0x700 + id). */
void hb_on_frame(const can_frame_t *f, uint32_t now_us);
void hb_process(uint32_t dt_us, uint32_t now_us);
/* true while the consumer is armed and its producer is alive. */
bool hb_consumer_alive(void);

#endif
