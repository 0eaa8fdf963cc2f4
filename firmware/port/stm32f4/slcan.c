/* slcan.c -- LAWICEL command interpreter and frame codec (see slcan.h). */
#include "slcan.h"

#include <stdint.h>

#include "app.h"
#include "hal.h"
#include "slcan_uart.h"

#define CR '\r'
#define BEL '\a'
#define SERIAL_NUMBER 0x0001u  /* = 0x1018:04 */
#define VERSION "V0100"        /* hardware 01, software 00 */
#define FLAG_RX_FULL 0x01u
#define FLAG_TX_FULL 0x02u
#define FLAG_OVERRUN 0x08u

static struct {
    const slcan_events_t *events;
    char line[SLCAN_LINE_MAX + 4u];
    unsigned len;
    bool discard;        /* rest of a line that overflowed or lost bytes */
    bool open, listen_only, timestamps;
    uint8_t flags;       /* F command, cleared when read */
    uint32_t sent_seen;  /* frames reported done to the core */
} s;

static const char k_hex[] = "0123456789ABCDEF";

/* Value of a hex digit, or -1. */
static int hexval(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    return -1;
}

/* n hex digits at p; -1 if any is not one. */
static int32_t hexn(const char *p, unsigned n)
{
    int32_t v = 0;
    for (unsigned i = 0; i < n; i++) {
        int d = hexval(p[i]);
        if (d < 0)
            return -1;
        v = (v << 4) | d;
    }
    return v;
}

/* Queues a reply line. */
static void reply(const char *text, unsigned len) { slcan_uart_put_reply(text, len); }
/* LAWICEL "done": CR. */
static void ok(void) { reply("\r", 1); }
/* LAWICEL "error": BEL. */
static void refuse(void) { reply("\a", 1); }

/* Channel closed, no time stamps, nothing buffered. */
void slcan_init(const slcan_events_t *events)
{
    s.events = events;
    s.len = 0;
    s.discard = false;
    s.open = s.listen_only = s.timestamps = false;
    s.flags = 0;
    s.sent_seen = slcan_uart_frames_sent();
}

/* Whether a host has opened the channel (O or L). */
bool slcan_is_open(void) { return s.open; }

/* Appends n hex digits of v. */
static unsigned put_hex(char *out, uint32_t v, unsigned n)
{
    for (unsigned i = 0; i < n; i++)
        out[i] = k_hex[(v >> (4u * (n - 1u - i))) & 0xFu];
    return n;
}

/* Encodes one of the node's frames as "tiiildd..[tttt]CR" and queues it. */
bool slcan_send(const can_frame_t *f)
{
    char line[SLCAN_LINE_MAX];
    unsigned n = 0, dlc = f->dlc > 8u ? 8u : f->dlc;
    line[n++] = 't';
    n += put_hex(&line[n], f->id & 0x7FFu, 3);
    line[n++] = (char)('0' + dlc);
    for (unsigned i = 0; i < dlc; i++)
        n += put_hex(&line[n], f->data[i], 2);
    if (s.timestamps)
        n += put_hex(&line[n], (hal_time_us() / 1000u) % 60000u, 4); /* ms, wraps each minute */
    line[n++] = CR;
    bool queued = slcan_uart_put_frame(line, n);
    if (!queued)
        s.flags |= FLAG_TX_FULL;
    return queued;
}

/* "tiiildd..": a standard data frame from the host. */
static void host_frame(const char *p, unsigned len)
{
    if (!s.open || s.listen_only || len < 5u) {
        refuse();
        return;
    }
    int32_t id = hexn(p + 1, 3), dlc = hexval(p[4]);
    if (id < 0 || id > 0x7FF || dlc < 0 || dlc > 8 || len != 5u + 2u * (unsigned)dlc) {
        refuse();
        return;
    }
    can_frame_t f = {.id = (uint16_t)id, .dlc = (uint8_t)dlc};
    for (int i = 0; i < dlc; i++) {
        int32_t b = hexn(p + 5 + 2 * i, 2);
        if (b < 0) {
            refuse();
            return;
        }
        f.data[i] = (uint8_t)b;
    }
    s.events->host_frame(&f);
    reply("z\r", 2);
}

/* "T...", "r...", "R...": valid but not for this node; acknowledged and ignored. */
static void foreign_frame(char kind)
{
    if (!s.open || s.listen_only) {
        refuse();
        return;
    }
    if (kind == 'T')
        reply("Z\r", 2);
    else
        reply("z\r", 2);
}

/* Opens the channel: the host becomes the node's bus. */
static void open_channel(bool listen_only)
{
    if (s.open) {
        refuse();
        return;
    }
    s.open = true;
    s.listen_only = listen_only;
    s.events->opened();
    slcan_uart_set_open(true);
    ok();
}

/* C: frames wait again; the node returns to CAN if it has one. */
static void close_channel(void)
{
    if (s.open) {
        s.open = false;
        slcan_uart_set_open(false);
        s.events->closed();
    }
    ok();
}

/* One complete line (without its CR). */
static void command(const char *p, unsigned len)
{
    char out[8];
    if (len == 0)
        return;
    switch (p[0]) {
    case 't': host_frame(p, len); break;
    case 'T':
    case 'r':
    case 'R': foreign_frame(p[0]); break;
    case 'O': open_channel(false); break;
    case 'L': open_channel(true); break;
    case 'C': close_channel(); break;
    case 'S':
        if (!s.open && len == 2 && p[1] == '8')
            ok();
        else
            refuse();
        break;
    case 'V': reply(VERSION "\r", 6); break;
    case 'N':
        out[0] = 'N';
        put_hex(&out[1], SERIAL_NUMBER, 4);
        out[5] = CR;
        reply(out, 6);
        break;
    case 'F':
        out[0] = 'F';
        put_hex(&out[1], s.flags | (slcan_uart_frames_full() ? FLAG_TX_FULL : 0u), 2);
        out[3] = CR;
        s.flags = 0;
        reply(out, 4);
        break;
    case 'Z':
        if (len == 2 && (p[1] == '0' || p[1] == '1')) {
            s.timestamps = p[1] == '1';
            ok();
        } else {
            refuse();
        }
        break;
    default: refuse(); break;
    }
}

/* Assembles received lines, executes them, and reports transmitted frames to the core. */
void slcan_poll(void)
{
    if (slcan_uart_take_rx_loss()) {
        s.flags |= FLAG_OVERRUN | FLAG_RX_FULL;
        s.discard = true; /* the line under way lost bytes */
        app_on_can_error(APP_CAN_RX_OVERRUN);
    }
    int c;
    while ((c = slcan_uart_getc()) >= 0) {
        if (c == CR) {
            if (s.discard)
                refuse();
            else
                command(s.line, s.len);
            s.len = 0;
            s.discard = false;
        } else if (c == '\n') {
            continue; /* tolerate CR LF */
        } else if (s.len < sizeof s.line) {
            s.line[s.len++] = (char)c;
        } else {
            s.discard = true;
        }
    }
    uint32_t sent = slcan_uart_frames_sent();
    while (s.sent_seen != sent) {
        s.sent_seen++;
        app_on_can_tx_done();
    }
}
