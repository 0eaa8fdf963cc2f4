/* heartbeat.c -- produce our heartbeat; watch the host's. */
#include "heartbeat.h"

#include "can_tx.h"
#include "nmt.h"
#include "od.h"

static struct {
    uint8_t node_id;
    uint32_t producer_elapsed_us;
    bool armed;            /* a heartbeat was seen since the consumer was configured */
    bool lost;             /* timeout reported, waiting for the producer to return */
    uint32_t last_seen_us;
    uint32_t configured;   /* 0x1016:01 when last armed */
    hb_lost_cb_t on_lost;
} s;

static uint32_t consumer_entry(void) { return g_od.consumer_heartbeat_time[0]; }

/* Re-arms the consumer when the host rewrites 0x1016:01. */
static uint32_t on_consumer_write(uint16_t id, int64_t value)
{
    (void)id;
    uint32_t v = (uint32_t)value;
    if (v & 0xFF000000u)
        return SDO_ABORT_INVALID_VALUE; /* bits 24-31 are reserved */
    uint8_t node = (uint8_t)(v >> 16);
    if ((v & 0xFFFFu) != 0 && (node == 0 || node > 127 || node == s.node_id))
        return SDO_ABORT_INVALID_VALUE;
    s.armed = false;
    s.lost = false;
    return 0;
}

static const od_hook_t k_consumer_hook = {0, on_consumer_write};

void hb_init(uint8_t node_id, hb_lost_cb_t on_lost)
{
    s.node_id = node_id;
    s.producer_elapsed_us = 0;
    s.armed = false;
    s.lost = false;
    s.on_lost = on_lost;
    od_set_hook(ODE_CONSUMER_HEARTBEAT_TIME_1, &k_consumer_hook);
}

void hb_restart(void) { s.producer_elapsed_us = 0; }

void hb_on_frame(const can_frame_t *f, uint32_t now_us)
{
    uint32_t c = consumer_entry();
    if ((c & 0xFFFFu) == 0 || f->dlc < 1)
        return;
    if ((f->id - 0x700u) != ((c >> 16) & 0x7Fu))
        return;
    s.last_seen_us = now_us;
    s.armed = true;
    s.lost = false;
}

void hb_process(uint32_t dt_us, uint32_t now_us)
{
    uint16_t period_ms = g_od.producer_heartbeat_time;
    if (period_ms && nmt_state() != NMT_INITIALISING) {
        s.producer_elapsed_us += dt_us;
        uint32_t period_us = (uint32_t)period_ms * 1000u;
        if (s.producer_elapsed_us >= period_us) {
            /* keep the remainder so the period is exact on average; restart after a long gap */
            s.producer_elapsed_us -= period_us;
            if (s.producer_elapsed_us >= period_us)
                s.producer_elapsed_us = 0;
            can_frame_t f = {.id = (uint16_t)(0x700u + s.node_id), .dlc = 1, .data = {(uint8_t)nmt_state()}};
            can_tx_send(&f);
        }
    }
    uint32_t c = consumer_entry();
    uint32_t timeout_us = (c & 0xFFFFu) * 1000u;
    if (timeout_us && s.armed && !s.lost && (uint32_t)(now_us - s.last_seen_us) > timeout_us) {
        s.lost = true;
        if (s.on_lost)
            s.on_lost((uint8_t)(c >> 16));
    }
}

bool hb_consumer_alive(void) { return s.armed && !s.lost; }
