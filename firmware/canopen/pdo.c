/* pdo.c -- mapping, change detection and reception of PDOs. */
#include "pdo.h"

#include <string.h>

#include "can_tx.h"
#include "emcy.h"
#include "hal.h"
#include "nmt.h"
#include "od.h"

#define COB_INVALID 0x80000000u
#define COB_EXTENDED 0x20000000u

typedef struct {
    uint8_t n;             /* mapped entries */
    uint16_t ids[8];
    uint8_t len;           /* bytes */
    bool stream;
    /* transmit side */
    uint8_t last[8];
    bool sent_once;
    uint32_t since_sent_us;
} pdo_map_t;

static struct {
    uint8_t node_id;
    pdo_map_t tx[PDO_COUNT], rx[PDO_COUNT];
    uint8_t stream_list[PDO_COUNT];
    unsigned n_stream;
} s;

/* --- dictionary views of the communication and mapping parameters ------------- */

static uint32_t tx_cob(unsigned n) { return g_od.tpdo_communication_parameter[n].cob_id_used_by_tpdo; }
static uint32_t rx_cob(unsigned n) { return g_od.rpdo_communication_parameter[n].cob_id_used_by_rpdo; }

static uint32_t map_value(bool tx, unsigned n, unsigned sub)
{
    uint16_t id;
    if (od_find((uint16_t)((tx ? 0x1A00u : 0x1600u) + n), (uint8_t)sub, &id))
        return 0;
    return (uint32_t)od_get(id);
}

/* Checks one mapping entry value: object exists, may be mapped this way, whole length. */
static uint32_t check_entry(bool tx, uint32_t v, uint16_t *id_out, uint8_t *bytes_out)
{
    uint16_t id;
    if (od_find((uint16_t)(v >> 16), (uint8_t)(v >> 8), &id))
        return SDO_ABORT_NOT_MAPPABLE;
    const od_entry_t *e = od_entry(id);
    if (!(e->attr & (tx ? OD_A_TPDO : OD_A_RPDO)))
        return SDO_ABORT_NOT_MAPPABLE;
    if ((v & 0xFFu) != 8u * e->size)
        return SDO_ABORT_NOT_MAPPABLE; /* only whole objects are mapped */
    *id_out = id;
    *bytes_out = (uint8_t)e->size;
    return 0;
}

/* Builds the runtime map of PDO n from `count` entries of its mapping parameter. */
static uint32_t compile(bool tx, unsigned n, unsigned count, pdo_map_t *out)
{
    pdo_map_t m = {0};
    unsigned bytes = 0;
    for (unsigned i = 0; i < count; i++) {
        uint8_t b;
        uint32_t a = check_entry(tx, map_value(tx, n, i + 1), &m.ids[i], &b);
        if (a)
            return a;
        bytes += b;
        uint16_t idx = od_entry(m.ids[i])->index;
        if (idx == ODX_SAMPLE || idx == ODX_LATCHED_POSITIONS)
            m.stream = true;
    }
    if (bytes > 8)
        return SDO_ABORT_PDO_LENGTH;
    m.n = (uint8_t)count;
    m.len = (uint8_t)bytes;
    if (out)
        *out = m;
    return 0;
}

static void rebuild_stream_list(void)
{
    s.n_stream = 0;
    for (unsigned n = 0; n < PDO_COUNT; n++)
        if (!(tx_cob(n) & COB_INVALID) && s.tx[n].stream && s.tx[n].n)
            s.stream_list[s.n_stream++] = (uint8_t)n;
}

/* --- write hooks ----------------------------------------------------------------- */

static bool hook_tx(uint16_t id) { return od_entry(id)->index >= 0x1800u; }
static unsigned hook_n(uint16_t id) { return od_entry(id)->index & 0x1FFu; }

static uint32_t on_cob_write(uint16_t id, int64_t value)
{
    bool tx = hook_tx(id);
    unsigned n = hook_n(id);
    uint32_t v = (uint32_t)value, old = tx ? tx_cob(n) : rx_cob(n);
    if (v & COB_EXTENDED)
        return SDO_ABORT_INVALID_VALUE; /* classic 11-bit identifiers only */
    if (!(old & COB_INVALID) && !(v & COB_INVALID) && (old & 0x7FFu) != (v & 0x7FFu))
        return SDO_ABORT_INVALID_VALUE; /* the identifier changes only while the PDO is invalid */
    if (!(v & COB_INVALID) && ((v & 0x7FFu) == 0 || (v & 0x7FFu) > 0x77Fu))
        return SDO_ABORT_INVALID_VALUE;
    if (tx)
        s.tx[n].sent_once = false; /* a PDO that becomes valid is sent at once */
    return 0;
}

static uint32_t on_type_write(uint16_t id, int64_t value)
{
    (void)id;
    return (value == 254 || value == 255) ? 0 : SDO_ABORT_INVALID_VALUE;
}

static uint32_t on_count_write(uint16_t id, int64_t value)
{
    bool tx = hook_tx(id);
    unsigned n = hook_n(id);
    uint32_t cob = tx ? tx_cob(n) : rx_cob(n);
    if (!(cob & COB_INVALID))
        return SDO_ABORT_UNSUPPORTED; /* set bit 31 of the COB-ID first (CiA 301 mapping procedure) */
    if (value > 8)
        return SDO_ABORT_VALUE_HIGH;
    pdo_map_t m;
    uint32_t a = compile(tx, n, (unsigned)value, &m);
    if (a)
        return a;
    if (tx) {
        m.since_sent_us = UINT32_MAX / 2;
        s.tx[n] = m;
    } else {
        s.rx[n] = m;
    }
    return 0;
}

static uint32_t on_entry_write(uint16_t id, int64_t value)
{
    bool tx = hook_tx(id);
    unsigned n = hook_n(id);
    uint32_t cob = tx ? tx_cob(n) : rx_cob(n);
    uint8_t count = (uint8_t)map_value(tx, n, 0);
    if (!(cob & COB_INVALID) || count != 0)
        return SDO_ABORT_UNSUPPORTED; /* invalidate the PDO and set sub-index 0 to 0 first */
    if (value == 0)
        return 0;
    uint16_t eid;
    uint8_t b;
    return check_entry(tx, (uint32_t)value, &eid, &b);
}

static const od_hook_t k_cob_hook = {0, on_cob_write};
static const od_hook_t k_type_hook = {0, on_type_write};
static const od_hook_t k_count_hook = {0, on_count_write};
static const od_hook_t k_entry_hook = {0, on_entry_write};

static void hook_pdo(uint16_t comm, uint16_t map)
{
    uint16_t id;
    if (!od_find(comm, 1, &id))
        od_set_hook(id, &k_cob_hook);
    if (!od_find(comm, 2, &id))
        od_set_hook(id, &k_type_hook);
    if (!od_find(map, 0, &id))
        od_set_hook(id, &k_count_hook);
    for (uint8_t sub = 1; sub <= 8; sub++)
        if (!od_find(map, sub, &id))
            od_set_hook(id, &k_entry_hook);
}

/* --- runtime ---------------------------------------------------------------------- */

void pdo_init(uint8_t node_id)
{
    memset(&s, 0, sizeof s);
    s.node_id = node_id;
    for (unsigned n = 0; n < PDO_COUNT; n++) {
        hook_pdo((uint16_t)(0x1800u + n), (uint16_t)(0x1A00u + n));
        hook_pdo((uint16_t)(0x1400u + n), (uint16_t)(0x1600u + n));
        /* defaults come from the EDS; a default that does not compile maps nothing */
        if (compile(true, n, (unsigned)map_value(true, n, 0), &s.tx[n]))
            s.tx[n].n = 0;
        if (compile(false, n, (unsigned)map_value(false, n, 0), &s.rx[n]))
            s.rx[n].n = 0;
    }
    for (unsigned n = 0; n < PDO_COUNT; n++)
        s.tx[n].since_sent_us = UINT32_MAX / 2; /* the inhibit time counts from a transmission */
    rebuild_stream_list();
}

void pdo_on_operational(void)
{
    for (unsigned n = 0; n < PDO_COUNT; n++)
        s.tx[n].sent_once = false;
}

static void pack(const pdo_map_t *m, uint8_t *out)
{
    unsigned pos = 0;
    for (unsigned i = 0; i < m->n; i++) {
        od_view_t v;
        if (od_read(m->ids[i], &v) == 0) {
            memcpy(out + pos, v.ptr, v.len);
            pos += v.len;
        }
    }
}

void pdo_process(uint32_t dt_us)
{
    rebuild_stream_list(); /* cheap, and follows COB-ID and mapping changes at once */
    if (nmt_state() != NMT_OPERATIONAL)
        return;
    for (unsigned n = 0; n < PDO_COUNT; n++) {
        pdo_map_t *m = &s.tx[n];
        if (m->since_sent_us < UINT32_MAX - dt_us)
            m->since_sent_us += dt_us;
        uint32_t cob = tx_cob(n);
        if ((cob & COB_INVALID) || m->stream || m->n == 0)
            continue;
        can_frame_t f = {.id = (uint16_t)(cob & 0x7FFu), .dlc = m->len};
        pack(m, f.data);
        uint32_t inhibit_us = (uint32_t)g_od.tpdo_communication_parameter[n].inhibit_time * 100u;
        uint32_t event_us = (uint32_t)g_od.tpdo_communication_parameter[n].event_timer * 1000u;
        bool changed = !m->sent_once || memcmp(f.data, m->last, m->len) != 0;
        bool due = event_us && m->since_sent_us >= event_us;
        if (changed && !due && m->since_sent_us < inhibit_us) {
            hal_request_wakeup(inhibit_us - m->since_sent_us); /* the change goes out when the inhibit ends */
            continue;
        }
        if (changed || due) {
            if (!can_tx_send(&f))
                continue;
            memcpy(m->last, f.data, m->len);
            m->sent_once = true;
            m->since_sent_us = 0;
        }
    }
}

bool pdo_on_frame(const can_frame_t *f)
{
    for (unsigned n = 0; n < PDO_COUNT; n++) {
        uint32_t cob = rx_cob(n);
        if ((cob & COB_INVALID) || (cob & 0x7FFu) != f->id)
            continue;
        if (nmt_state() != NMT_OPERATIONAL)
            return true;
        const pdo_map_t *m = &s.rx[n];
        if (f->dlc < m->len) {
            uint8_t info[5] = {(uint8_t)(n + 1), f->dlc, m->len, 0, 0};
            emcy_event(EMCY_PDO_LENGTH, info);
            return true;
        }
        unsigned pos = 0;
        for (unsigned i = 0; i < m->n; i++) {
            const od_entry_t *e = od_entry(m->ids[i]);
            od_write(m->ids[i], f->data + pos, e->size); /* refused values are dropped */
            pos += e->size;
        }
        return true;
    }
    return false;
}

unsigned pdo_stream_count(void) { return s.n_stream; }

bool pdo_pack_stream(unsigned k, can_frame_t *out)
{
    if (k >= s.n_stream || nmt_state() != NMT_OPERATIONAL)
        return false;
    unsigned n = s.stream_list[k];
    out->id = (uint16_t)(tx_cob(n) & 0x7FFu);
    out->dlc = s.tx[n].len;
    memset(out->data, 0, 8);
    pack(&s.tx[n], out->data);
    return true;
}
