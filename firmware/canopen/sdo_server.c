/* sdo_server.c -- SDO server state machine. */
#include "sdo_server.h"

#include <string.h>

#include "can_tx.h"
#include "od.h"

#define SDO_DOWNLOAD_MAX 32u  /* no writable entry is longer; longer writes abort */
#define BLOCK_SEGMENTS_MAX 127u

typedef enum {
    ST_IDLE,
    ST_DOWNLOAD,        /* segmented download in progress */
    ST_UPLOAD,          /* segmented upload in progress */
    ST_BLOCK_WAIT_START,
    ST_BLOCK_SENDING,
    ST_BLOCK_WAIT_ACK,
    ST_BLOCK_WAIT_END,
} sdo_state_t;

static struct {
    uint8_t node_id;
    sdo_state_t st;
    uint16_t index;
    uint8_t sub;
    uint16_t id;
    uint8_t toggle;
    uint32_t idle_us;
    /* download */
    uint8_t buf[SDO_DOWNLOAD_MAX];
    uint32_t len;
    uint32_t size;
    int size_known;
    /* upload (segmented and block) */
    od_view_t view;
    uint32_t pos;          /* next byte to send */
    /* block upload */
    int crc_on;
    uint8_t blksize;
    uint8_t seq;           /* last segment number sent in this block */
    uint32_t block_start;  /* first byte of the current block */
} s;

static void send(const uint8_t d[8])
{
    can_frame_t f = {.id = (uint16_t)(0x580u + s.node_id), .dlc = 8};
    memcpy(f.data, d, 8);
    can_tx_send(&f);
}

static void put_u32(uint8_t *d, uint32_t v)
{
    d[0] = (uint8_t)v;
    d[1] = (uint8_t)(v >> 8);
    d[2] = (uint8_t)(v >> 16);
    d[3] = (uint8_t)(v >> 24);
}

static void put_mux(uint8_t *d, uint16_t index, uint8_t sub)
{
    d[1] = (uint8_t)index;
    d[2] = (uint8_t)(index >> 8);
    d[3] = sub;
}

static void abort_transfer(uint16_t index, uint8_t sub, uint32_t code)
{
    uint8_t d[8] = {0x80};
    put_mux(d, index, sub);
    put_u32(&d[4], code);
    send(d);
    s.st = ST_IDLE;
}

/* CRC-16-CCITT (polynomial 0x1021, initial value 0), as CiA 301 block transfer uses. */
static uint16_t crc16(uint16_t crc, const uint8_t *p, uint32_t n)
{
    while (n--) {
        crc ^= (uint16_t)(*p++) << 8;
        for (int i = 0; i < 8; i++)
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    }
    return crc;
}

/* Resolves the multiplexer of an initiate request; aborts on failure. */
static int resolve(const uint8_t *d)
{
    s.index = (uint16_t)(d[1] | (d[2] << 8));
    s.sub = d[3];
    uint32_t a = od_find(s.index, s.sub, &s.id);
    if (a) {
        abort_transfer(s.index, s.sub, a);
        return 0;
    }
    return 1;
}

static void download_initiate(const uint8_t *d)
{
    if (!resolve(d))
        return;
    const od_entry_t *e = od_entry(s.id);
    if (!(e->attr & OD_A_W) || (e->attr & OD_A_CONST)) {
        abort_transfer(s.index, s.sub, SDO_ABORT_READ_ONLY);
        return;
    }
    uint8_t cmd = d[0];
    int expedited = (cmd >> 1) & 1, size_ind = cmd & 1;
    if (expedited) {
        uint32_t n = size_ind ? 4u - ((cmd >> 2) & 3u) : e->size;
        if (!size_ind && n > 4)
            n = 4;
        uint32_t a = od_write(s.id, &d[4], n);
        if (a) {
            abort_transfer(s.index, s.sub, a);
            return;
        }
        uint8_t r[8] = {0x60};
        put_mux(r, s.index, s.sub);
        send(r);
        s.st = ST_IDLE;
        return;
    }
    s.size_known = size_ind;
    s.size = size_ind ? (uint32_t)(d[4] | (d[5] << 8) | (d[6] << 16) | ((uint32_t)d[7] << 24)) : 0;
    if (size_ind && s.size > SDO_DOWNLOAD_MAX) {
        abort_transfer(s.index, s.sub, SDO_ABORT_TOO_LONG);
        return;
    }
    s.len = 0;
    s.toggle = 0;
    s.st = ST_DOWNLOAD;
    uint8_t r[8] = {0x60};
    put_mux(r, s.index, s.sub);
    send(r);
}

static void download_segment(const uint8_t *d)
{
    uint8_t t = (d[0] >> 4) & 1;
    if (t != s.toggle) {
        abort_transfer(s.index, s.sub, SDO_ABORT_TOGGLE);
        return;
    }
    uint32_t n = 7u - ((d[0] >> 1) & 7u);
    if (s.len + n > SDO_DOWNLOAD_MAX) {
        abort_transfer(s.index, s.sub, SDO_ABORT_TOO_LONG);
        return;
    }
    memcpy(&s.buf[s.len], &d[1], n);
    s.len += n;
    if (d[0] & 1) { /* last segment */
        if (s.size_known && s.len != s.size) {
            abort_transfer(s.index, s.sub, s.len > s.size ? SDO_ABORT_TOO_LONG : SDO_ABORT_TOO_SHORT);
            return;
        }
        uint32_t a = od_write(s.id, s.buf, s.len);
        if (a) {
            abort_transfer(s.index, s.sub, a);
            return;
        }
        s.st = ST_IDLE;
    }
    uint8_t r[8] = {(uint8_t)(0x20u | (t << 4))};
    send(r);
    s.toggle ^= 1;
}

static void upload_initiate(const uint8_t *d)
{
    if (!resolve(d))
        return;
    uint32_t a = od_read(s.id, &s.view);
    if (a) {
        abort_transfer(s.index, s.sub, a);
        return;
    }
    uint8_t r[8] = {0};
    put_mux(r, s.index, s.sub);
    if (s.view.len >= 1 && s.view.len <= 4) {
        r[0] = (uint8_t)(0x43u | ((4u - s.view.len) << 2));
        memcpy(&r[4], s.view.ptr, s.view.len);
        send(r);
        s.st = ST_IDLE;
        return;
    }
    r[0] = 0x41;
    put_u32(&r[4], s.view.len);
    send(r);
    s.pos = 0;
    s.toggle = 0;
    s.st = ST_UPLOAD;
}

static void upload_segment(const uint8_t *d)
{
    uint8_t t = (d[0] >> 4) & 1;
    if (t != s.toggle) {
        abort_transfer(s.index, s.sub, SDO_ABORT_TOGGLE);
        return;
    }
    uint32_t left = s.view.len - s.pos;
    uint32_t n = left > 7 ? 7 : left;
    uint8_t r[8] = {0};
    memcpy(&r[1], s.view.ptr + s.pos, n);
    s.pos += n;
    int last = s.pos >= s.view.len;
    r[0] = (uint8_t)((t << 4) | ((7u - n) << 1) | (last ? 1u : 0u));
    send(r);
    s.toggle ^= 1;
    if (last)
        s.st = ST_IDLE;
}

static void block_upload(const uint8_t *d)
{
    uint8_t cs = d[0] & 3u;
    if (cs == 0) { /* initiate */
        if (!resolve(d))
            return;
        uint32_t a = od_read(s.id, &s.view);
        if (a) {
            abort_transfer(s.index, s.sub, a);
            return;
        }
        if (d[4] < 1 || d[4] > BLOCK_SEGMENTS_MAX) {
            abort_transfer(s.index, s.sub, SDO_ABORT_BLOCK_SIZE);
            return;
        }
        s.crc_on = (d[0] >> 2) & 1;
        s.blksize = d[4];
        uint8_t r[8] = {0xC6}; /* scs 6, server CRC support, size indicated, ss 0 */
        put_mux(r, s.index, s.sub);
        put_u32(&r[4], s.view.len);
        send(r);
        s.pos = 0;
        s.block_start = 0;
        s.seq = 0;
        s.st = ST_BLOCK_WAIT_START;
        return;
    }
    if (cs == 3 && s.st == ST_BLOCK_WAIT_START) { /* start */
        s.st = ST_BLOCK_SENDING;
        return;
    }
    if (cs == 2 && s.st == ST_BLOCK_WAIT_ACK) { /* block acknowledged up to ackseq */
        uint8_t ackseq = d[1];
        if (ackseq > s.seq) {
            abort_transfer(s.index, s.sub, SDO_ABORT_BLOCK_SEQUENCE);
            return;
        }
        if (d[2] < 1 || d[2] > BLOCK_SEGMENTS_MAX) {
            abort_transfer(s.index, s.sub, SDO_ABORT_BLOCK_SIZE);
            return;
        }
        uint32_t acked = s.block_start + 7u * ackseq;
        if (acked > s.view.len)
            acked = s.view.len;
        s.block_start = acked; /* resend from here what was not acknowledged */
        s.pos = acked;
        s.blksize = d[2];
        s.seq = 0;
        if (acked >= s.view.len) {
            uint32_t n_last = s.view.len % 7u;
            uint8_t unused = (uint8_t)(s.view.len == 0 ? 7u : (n_last ? 7u - n_last : 0u));
            uint8_t r[8] = {(uint8_t)(0xC1u | (unused << 2))};
            if (s.crc_on) {
                uint16_t c = crc16(0, s.view.ptr, s.view.len);
                r[1] = (uint8_t)c;
                r[2] = (uint8_t)(c >> 8);
            }
            send(r);
            s.st = ST_BLOCK_WAIT_END;
        } else {
            s.st = ST_BLOCK_SENDING;
        }
        return;
    }
    if (cs == 1 && s.st == ST_BLOCK_WAIT_END) { /* end confirmed */
        s.st = ST_IDLE;
        return;
    }
    abort_transfer(s.index, s.sub, SDO_ABORT_COMMAND);
}

/* Emits the segments of the current block while the transmit queue has room. */
static void block_send(void)
{
    while (s.st == ST_BLOCK_SENDING && can_tx_space() > 4) {
        uint32_t left = s.view.len - s.pos;
        uint32_t n = left > 7 ? 7 : left;
        uint8_t r[8] = {0};
        memcpy(&r[1], s.view.ptr + s.pos, n);
        s.pos += n;
        s.seq++;
        int last = s.pos >= s.view.len;
        r[0] = (uint8_t)((last ? 0x80u : 0u) | s.seq);
        send(r);
        if (last || s.seq >= s.blksize)
            s.st = ST_BLOCK_WAIT_ACK;
    }
}

void sdo_init(uint8_t node_id)
{
    memset(&s, 0, sizeof s);
    s.node_id = node_id;
}

void sdo_reset(void) { s.st = ST_IDLE; }

void sdo_on_frame(const can_frame_t *f)
{
    if (f->dlc != 8) /* CiA 301: SDO frames always carry 8 bytes */
        return;
    const uint8_t *d = f->data;
    s.idle_us = 0;
    uint8_t ccs = d[0] >> 5;
    switch (ccs) {
    case 1: download_initiate(d); break;
    case 2: upload_initiate(d); break;
    case 0:
        if (s.st == ST_DOWNLOAD)
            download_segment(d);
        else
            abort_transfer(s.index, s.sub, SDO_ABORT_COMMAND);
        break;
    case 3:
        if (s.st == ST_UPLOAD)
            upload_segment(d);
        else
            abort_transfer(s.index, s.sub, SDO_ABORT_COMMAND);
        break;
    case 4: s.st = ST_IDLE; break; /* abort from the client: nothing to answer */
    case 5: block_upload(d); break;
    default: /* 6 block download is not offered; 7 is no command */
        abort_transfer((uint16_t)(d[1] | (d[2] << 8)), d[3], SDO_ABORT_COMMAND);
        break;
    }
    block_send();
}

void sdo_process(uint32_t dt_us)
{
    if (s.st == ST_IDLE)
        return;
    block_send();
    s.idle_us += dt_us;
    if (s.idle_us > SDO_TIMEOUT_US)
        abort_transfer(s.index, s.sub, SDO_ABORT_TIMEOUT);
}
