/* nmt.c -- NMT slave: boot-up, start/stop/pre-operational, resets. */
#include "nmt.h"

#include "can_tx.h"

static struct {
    uint8_t node_id;
    nmt_state_t state;
    nmt_reset_t reset;
    nmt_change_cb_t on_change;
} s;

void nmt_init(uint8_t node_id, nmt_change_cb_t on_change)
{
    s.node_id = node_id;
    s.state = NMT_INITIALISING;
    s.reset = NMT_RESET_NONE;
    s.on_change = on_change;
}

static void enter(nmt_state_t to)
{
    nmt_state_t from = s.state;
    s.state = to;
    if (from != to && s.on_change)
        s.on_change(from, to);
}

void nmt_boot(void)
{
    can_frame_t f = {.id = (uint16_t)(0x700u + s.node_id), .dlc = 1, .data = {0x00}};
    can_tx_send(&f);
    enter(NMT_PRE_OPERATIONAL);
}

void nmt_on_frame(const can_frame_t *f)
{
    if (f->dlc < 2)
        return;
    uint8_t target = f->data[1];
    if (target != 0 && target != s.node_id)
        return;
    switch (f->data[0]) {
    case 0x01: enter(NMT_OPERATIONAL); break;
    case 0x02: enter(NMT_STOPPED); break;
    case 0x80: enter(NMT_PRE_OPERATIONAL); break;
    case 0x81: s.reset = NMT_RESET_NODE; break;
    case 0x82: s.reset = NMT_RESET_COMM; break;
    default: break;
    }
}

nmt_state_t nmt_state(void) { return s.state; }

nmt_reset_t nmt_take_reset(void)
{
    nmt_reset_t r = s.reset;
    s.reset = NMT_RESET_NONE;
    return r;
}
