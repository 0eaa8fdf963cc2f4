/* sil_bus.c -- bit-accurate classic CAN at 1 Mbit/s between the firmware's controller
 * and the host, with arbitration by identifier and fault injection. */
#include "sil_bus.h"

#include <string.h>

#include "app.h"

#define MAILBOXES 3
#define HOST_TX_LEN 4096
#define HOST_RX_LEN 65536
#define ERROR_FRAME_BITS 20u   /* error flag, delimiter and intermission after a destroyed frame */
#define BUS_OFF_RECOVERY_US 1408u /* 128 occurrences of 11 recessive bits */

typedef struct {
    bool used;
    can_frame_t f;
    uint64_t order;
} mailbox_t;

static struct {
    mailbox_t mb[MAILBOXES];
    uint64_t mb_order;
    sil_frame_t host_tx[HOST_TX_LEN];
    unsigned host_tx_head, host_tx_n;
    sil_frame_t host_rx[HOST_RX_LEN];
    unsigned host_rx_head, host_rx_n;
    /* frame on the bus */
    bool busy;
    uint64_t end;
    int from_device;
    int mb_index;
    bool destroyed;
    can_frame_t cur;
    /* controller error state */
    uint32_t tec;
    uint32_t error_state;
    uint64_t recover_at;
    bool recovering;
    /* faults */
    uint32_t drop_to_host, drop_from_host, error_frames;
    uint32_t host_delay_us;
    sil_bus_stats_t st;
} s;

/* CRC-15 of CAN (polynomial 0x4599) over a bit sequence. */
static uint16_t crc15(const uint8_t *bits, unsigned n)
{
    uint16_t crc = 0;
    for (unsigned i = 0; i < n; i++) {
        unsigned nxt = bits[i] ^ ((crc >> 14) & 1u);
        crc = (uint16_t)((crc << 1) & 0x7FFFu);
        if (nxt)
            crc ^= 0x4599u;
    }
    return crc;
}

uint32_t bus_frame_bits(uint32_t id, uint32_t dlc, const uint8_t *data)
{
    uint8_t bits[128];
    unsigned n = 0;
    if (dlc > 8)
        dlc = 8;
    bits[n++] = 0; /* SOF */
    for (int i = 10; i >= 0; i--)
        bits[n++] = (id >> i) & 1u;
    bits[n++] = 0; /* RTR */
    bits[n++] = 0; /* IDE */
    bits[n++] = 0; /* r0 */
    for (int i = 3; i >= 0; i--)
        bits[n++] = (dlc >> i) & 1u;
    for (unsigned b = 0; b < dlc; b++)
        for (int i = 7; i >= 0; i--)
            bits[n++] = (data[b] >> i) & 1u;
    uint16_t crc = crc15(bits, n);
    for (int i = 14; i >= 0; i--)
        bits[n++] = (crc >> i) & 1u;
    unsigned stuffed = 0, run = 0;
    int last = -1;
    for (unsigned i = 0; i < n; i++) {
        if (bits[i] == last)
            run++;
        else {
            last = bits[i];
            run = 1;
        }
        if (run == 5) { /* a complementary stuff bit follows and starts the next run */
            stuffed++;
            last = !bits[i];
            run = 1;
        }
    }
    /* + CRC delimiter, ACK slot and delimiter, end of frame, intermission */
    return n + stuffed + 1u + 2u + 7u + 3u;
}

void bus_reset(void)
{
    memset(&s, 0, sizeof s);
}

static void host_deliver(const can_frame_t *f, uint64_t t)
{
    if (s.drop_to_host) {
        s.drop_to_host--;
        s.st.dropped_to_host++;
        return;
    }
    if (s.host_rx_n >= HOST_RX_LEN) {
        s.st.dropped_to_host++;
        return;
    }
    sil_frame_t *o = &s.host_rx[(s.host_rx_head + s.host_rx_n) % HOST_RX_LEN];
    s.host_rx_n++;
    o->t_us = t;
    o->id = f->id;
    o->dlc = f->dlc;
    memcpy(o->data, f->data, 8);
}

static void set_error_state(uint32_t st)
{
    if (st == s.error_state)
        return;
    s.error_state = st;
    app_on_can_error(st == 0 ? APP_CAN_ERROR_ACTIVE : st == 1 ? APP_CAN_ERROR_PASSIVE : APP_CAN_BUS_OFF);
}

static void start_next(uint64_t now)
{
    if (s.busy)
        return;
    int best = -1;
    uint32_t best_id = 0xFFFFFFFFu;
    uint64_t best_order = 0;
    if (s.error_state != 2) {
        for (int i = 0; i < MAILBOXES; i++) {
            if (!s.mb[i].used)
                continue;
            /* lowest identifier wins; among equal ones the older mailbox */
            if (s.mb[i].f.id < best_id || (s.mb[i].f.id == best_id && s.mb[i].order < best_order)) {
                best = i;
                best_id = s.mb[i].f.id;
                best_order = s.mb[i].order;
            }
        }
    }
    bool host_ready = s.host_tx_n > 0 && s.host_tx[s.host_tx_head].t_us + s.host_delay_us <= now;
    if (host_ready && s.host_tx[s.host_tx_head].id < best_id) {
        sil_frame_t *h = &s.host_tx[s.host_tx_head];
        s.cur.id = (uint16_t)h->id;
        s.cur.dlc = h->dlc;
        memcpy(s.cur.data, h->data, 8);
        s.from_device = 0;
    } else if (best >= 0) {
        s.cur = s.mb[best].f;
        s.from_device = 1;
        s.mb_index = best;
    } else {
        return;
    }
    s.busy = true;
    s.destroyed = s.from_device && s.error_frames > 0;
    uint32_t bits = bus_frame_bits(s.cur.id, s.cur.dlc, s.cur.data);
    if (s.destroyed) {
        s.error_frames--;
        bits = bits / 2 + ERROR_FRAME_BITS;
    }
    s.end = now + bits;
    if (s.from_device)
        s.st.bits_device += bits;
    else
        s.st.bits_host += bits;
}

bool bus_device_send(const can_frame_t *f, uint64_t now)
{
    if (s.error_state == 2)
        return false;
    for (int i = 0; i < MAILBOXES; i++) {
        if (s.mb[i].used)
            continue;
        s.mb[i].used = true;
        s.mb[i].f = *f;
        s.mb[i].order = s.mb_order++;
        start_next(now);
        return true;
    }
    return false;
}

void bus_device_recover(uint64_t now)
{
    if (s.error_state == 2 && !s.recovering) {
        s.recovering = true;
        s.recover_at = now + BUS_OFF_RECOVERY_US;
    }
}

int bus_host_send(const sil_frame_t *f, uint64_t now)
{
    if (s.drop_from_host) {
        s.drop_from_host--;
        s.st.dropped_from_host++;
        return 1;
    }
    if (s.host_tx_n >= HOST_TX_LEN)
        return 0;
    sil_frame_t *o = &s.host_tx[(s.host_tx_head + s.host_tx_n) % HOST_TX_LEN];
    *o = *f;
    o->t_us = now;
    s.host_tx_n++;
    if (s.host_tx_n > s.st.host_queue_max)
        s.st.host_queue_max = s.host_tx_n;
    start_next(now);
    return 1;
}

int bus_host_take(sil_frame_t *out, int max)
{
    int n = 0;
    while (n < max && s.host_rx_n > 0) {
        out[n++] = s.host_rx[s.host_rx_head];
        s.host_rx_head = (s.host_rx_head + 1) % HOST_RX_LEN;
        s.host_rx_n--;
    }
    return n;
}

int bus_host_pending(void) { return (int)s.host_rx_n; }

uint64_t bus_next_event(void)
{
    uint64_t t = UINT64_MAX;
    if (s.busy)
        t = s.end;
    if (s.recovering && s.recover_at < t)
        t = s.recover_at;
    if (!s.busy && s.host_tx_n > 0 && s.host_delay_us) {
        uint64_t h = s.host_tx[s.host_tx_head].t_us + s.host_delay_us;
        if (h < t)
            t = h;
    }
    return t;
}

void bus_process(uint64_t now)
{
    if (s.recovering && now >= s.recover_at) {
        s.recovering = false;
        s.tec = 0;
        set_error_state(0);
    }
    if (s.busy && now >= s.end) {
        s.busy = false;
        if (s.from_device) {
            if (s.destroyed) {
                s.st.error_frames++;
                s.tec += 8;
                if (s.tec >= 256) {
                    for (int i = 0; i < MAILBOXES; i++)
                        s.mb[i].used = false;
                    set_error_state(2);
                } else if (s.tec >= 128) {
                    set_error_state(1);
                }
            } else {
                s.mb[s.mb_index].used = false;
                s.st.frames_device++;
                if (s.tec > 0)
                    s.tec--;
                if (s.error_state == 1 && s.tec < 128)
                    set_error_state(0);
                host_deliver(&s.cur, now);
                app_on_can_tx_done();
            }
        } else {
            s.host_tx_head = (s.host_tx_head + 1) % HOST_TX_LEN;
            s.host_tx_n--;
            s.st.frames_host++;
            if (s.error_state != 2)
                app_on_can_rx(&s.cur);
        }
    }
    start_next(now);
}

bool bus_busy(void)
{
    if (s.busy || s.host_tx_n > 0 || s.recovering)
        return true;
    for (int i = 0; i < MAILBOXES; i++)
        if (s.mb[i].used)
            return true;
    return false;
}

void bus_stats(sil_bus_stats_t *out)
{
    *out = s.st;
    out->tec = s.tec;
    out->error_state = s.error_state;
}

void bus_fault(int kind, uint32_t count, uint64_t now)
{
    switch (kind) {
    case SIL_FAULT_DROP_TO_HOST: s.drop_to_host = count; break;
    case SIL_FAULT_DROP_FROM_HOST: s.drop_from_host = count; break;
    case SIL_FAULT_ERROR_FRAMES: s.error_frames = count; break;
    case SIL_FAULT_BUS_OFF:
        for (int i = 0; i < MAILBOXES; i++)
            s.mb[i].used = false;
        s.tec = 256;
        set_error_state(2);
        break;
    case SIL_FAULT_DELAY_HOST: s.host_delay_us = count; break;
    default: break;
    }
    (void)now;
}
