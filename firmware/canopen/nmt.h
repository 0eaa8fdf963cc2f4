/* nmt.h -- NMT slave state machine (CiA 301). */
#ifndef NMT_H
#define NMT_H

#include <stdint.h>

#include "can_frame.h"

typedef enum {
    NMT_INITIALISING = 0x00,
    NMT_STOPPED = 0x04,
    NMT_OPERATIONAL = 0x05,
    NMT_PRE_OPERATIONAL = 0x7F,
} nmt_state_t;

typedef enum { NMT_RESET_NONE, NMT_RESET_NODE, NMT_RESET_COMM } nmt_reset_t;

/* Called on every state change (old, new). */
typedef void (*nmt_change_cb_t)(nmt_state_t from, nmt_state_t to);

void nmt_init(uint8_t node_id, nmt_change_cb_t on_change);
/* Sends the boot-up message and enters PRE-OPERATIONAL. */
void nmt_boot(void);
/* Handles an NMT command frame (identifier 0). */
void nmt_on_frame(const can_frame_t *f);
nmt_state_t nmt_state(void);
/* A reset requested by the master, executed by the application's main loop. */
nmt_reset_t nmt_take_reset(void);

#endif
