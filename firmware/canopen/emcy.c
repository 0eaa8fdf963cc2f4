/* emcy.c -- emergency messages, error register and pre-defined error field. */
#include "emcy.h"

#include <string.h>

#include "can_tx.h"
#include "hal.h"
#include "nmt.h"
#include "od.h"

#define EMCY_ACTIVE_MAX 8u
#define EMCY_PENDING_MAX 8u

static struct {
    uint8_t node_id;
    uint16_t active[EMCY_ACTIVE_MAX];
    unsigned n_active;
    can_frame_t pending[EMCY_PENDING_MAX];
    unsigned n_pending;
    uint32_t since_last_us;
} s;

/* Error register bits of one error code's class. */
static uint8_t class_bits(uint16_t code)
{
    switch (code >> 12) {
    case 0x2: return 0x02; /* current */
    case 0x3: return 0x04; /* voltage */
    case 0x4: return 0x08; /* temperature */
    case 0x8: return 0x10; /* communication */
    case 0xF: return 0x80; /* device specific */
    default: return 0x00;  /* generic only */
    }
}

static uint8_t register_value(void)
{
    uint8_t r = 0;
    for (unsigned i = 0; i < s.n_active; i++)
        r |= (uint8_t)(0x01u | class_bits(s.active[i]));
    return r;
}

/* Newest first in 0x1003, at most its 8 places. */
static void history_push(uint16_t code, const uint8_t info[5])
{
    uint32_t entry = code | ((uint32_t)(info ? info[0] | (info[1] << 8) : 0) << 16);
    for (unsigned i = 7; i > 0; i--)
        g_od.pre_defined_error_field[i] = g_od.pre_defined_error_field[i - 1];
    g_od.pre_defined_error_field[0] = entry;
    if (g_od.pre_defined_error_field_count < 8)
        g_od.pre_defined_error_field_count++;
}

static void queue(uint16_t code, const uint8_t info[5])
{
    can_frame_t f = {.id = (uint16_t)(g_od.cob_id_emcy & 0x7FFu), .dlc = 8};
    f.data[0] = (uint8_t)code;
    f.data[1] = (uint8_t)(code >> 8);
    f.data[2] = g_od.error_register;
    if (info)
        memcpy(&f.data[3], info, 5);
    if (s.n_pending < EMCY_PENDING_MAX)
        s.pending[s.n_pending++] = f;
}

/* 0x1003:00 accepts only 0, which clears the history. */
static uint32_t on_history_write(uint16_t id, int64_t v)
{
    (void)id;
    if (v != 0)
        return SDO_ABORT_INVALID_VALUE;
    memset(g_od.pre_defined_error_field, 0, sizeof g_od.pre_defined_error_field);
    return 0;
}

static const od_hook_t k_history_hook = {0, on_history_write};

void emcy_init(uint8_t node_id)
{
    memset(&s, 0, sizeof s);
    s.node_id = node_id;
    s.since_last_us = UINT32_MAX / 2;
    g_od.error_register = 0;
    od_set_hook(ODE_PRE_DEFINED_ERROR_FIELD_COUNT, &k_history_hook);
}

int emcy_active(uint16_t code)
{
    for (unsigned i = 0; i < s.n_active; i++)
        if (s.active[i] == code)
            return 1;
    return 0;
}

void emcy_raise(uint16_t code, const uint8_t info[5])
{
    if (emcy_active(code))
        return;
    if (s.n_active < EMCY_ACTIVE_MAX)
        s.active[s.n_active++] = code;
    g_od.error_register = register_value();
    history_push(code, info);
    queue(code, info);
}

void emcy_event(uint16_t code, const uint8_t info[5])
{
    uint8_t saved = g_od.error_register;
    g_od.error_register = (uint8_t)(saved | 0x01u | class_bits(code));
    history_push(code, info);
    queue(code, info);
    g_od.error_register = saved;
}

void emcy_clear(uint16_t code)
{
    for (unsigned i = 0; i < s.n_active; i++) {
        if (s.active[i] != code)
            continue;
        s.active[i] = s.active[--s.n_active];
        g_od.error_register = register_value();
        if (s.n_active == 0)
            queue(EMCY_ERROR_RESET, 0);
        return;
    }
}

void emcy_process(uint32_t dt_us)
{
    if (s.since_last_us < UINT32_MAX - dt_us)
        s.since_last_us += dt_us;
    if (s.n_pending == 0)
        return;
    nmt_state_t st = nmt_state();
    if (st == NMT_STOPPED || st == NMT_INITIALISING)
        return; /* EMCY is not sent in STOPPED; it goes out once the node is started again */
    uint32_t inhibit_us = (uint32_t)g_od.inhibit_time_emcy * 100u;
    if (s.since_last_us < inhibit_us)
        hal_request_wakeup(inhibit_us - s.since_last_us);
    while (s.n_pending && s.since_last_us >= inhibit_us && can_tx_space() > 0) {
        can_tx_send(&s.pending[0]);
        for (unsigned i = 1; i < s.n_pending; i++)
            s.pending[i - 1] = s.pending[i];
        s.n_pending--;
        s.since_last_us = 0;
        if (inhibit_us)
            break;
    }
}
