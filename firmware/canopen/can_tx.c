/* can_tx.c -- service-frame priority queue and sample-stream pull. */
#include "can_tx.h"

#include "hal.h"

static struct {
    can_frame_t q[CAN_TX_QUEUE_LEN];
    unsigned n;
    can_tx_source_t stream;
    can_frame_t held;     /* a frame the controller refused, sent first next time */
    bool has_held;
    unsigned overflows;
} s;

void can_tx_init(void)
{
    s.n = 0;
    s.has_held = false;
    s.overflows = 0;
    s.stream = 0;
}

/* Insert keeping identifier order, first come first served among equal ones. */
bool can_tx_send(const can_frame_t *f)
{
    if (s.n >= CAN_TX_QUEUE_LEN) {
        s.overflows++;
        return false;
    }
    unsigned i = s.n;
    while (i > 0 && s.q[i - 1].id > f->id) {
        s.q[i] = s.q[i - 1];
        i--;
    }
    s.q[i] = *f;
    s.n++;
    return true;
}

unsigned can_tx_space(void) { return CAN_TX_QUEUE_LEN - s.n; }

void can_tx_set_stream(can_tx_source_t source) { s.stream = source; }

void can_tx_pump(void)
{
    for (;;) {
        if (s.has_held) {
            if (!hal_can_send(&s.held))
                return;
            s.has_held = false;
            continue;
        }
        if (s.n > 0) {
            if (!hal_can_send(&s.q[0]))
                return;
            for (unsigned i = 1; i < s.n; i++)
                s.q[i - 1] = s.q[i];
            s.n--;
            continue;
        }
        if (!s.stream || !s.stream(&s.held))
            return;
        s.has_held = true;
    }
}

void can_tx_flush(void)
{
    s.n = 0;
    s.has_held = false;
}

unsigned can_tx_overflows(void) { return s.overflows; }
