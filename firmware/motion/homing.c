/* homing.c -- homing sequences (see homing.h). */
#include "homing.h"

#include "hal.h"

bool homing_supported(int8_t m)
{
    return (m >= 17 && m <= 22) || m == 35 || m == 37;
}

bool homing_active(const homing_t *h)
{
    return h->phase == HM_SEEK || h->phase == HM_BACK || h->phase == HM_FINAL || h->phase == HM_RETURN;
}

static void run(homing_t *h, ramp_t *r, int8_t dir, uint32_t speed, const homing_params_t *p)
{
    h->edge = false;
    h->moving = true;
    h->phase_start = r->pos;
    ramp_run_at(r, dir * (int32_t)speed, p->acc, p->acc);
}

void homing_start(homing_t *h, ramp_t *r, int8_t method, uint8_t sw, const homing_params_t *p)
{
    h->max_travel = p->max_travel;
    if (method == 35 || method == 37) {
        ramp_set_position(r, p->home_offset);
        h->phase = HM_DONE;
        return;
    }
    bool active_positive;
    switch (method) {
    case 17: h->mask = HAL_SW_NEG_LIMIT; active_positive = false; h->final_dir = 1; break;
    case 18: h->mask = HAL_SW_POS_LIMIT; active_positive = true; h->final_dir = -1; break;
    case 19: h->mask = HAL_SW_HOME; active_positive = true; h->final_dir = -1; break;
    case 20: h->mask = HAL_SW_HOME; active_positive = true; h->final_dir = 1; break;
    case 21: h->mask = HAL_SW_HOME; active_positive = false; h->final_dir = 1; break;
    case 22: h->mask = HAL_SW_HOME; active_positive = false; h->final_dir = -1; break;
    default: h->phase = HM_ERROR; return;
    }
    /* the final approach starts on the side opposite to its direction */
    bool start_positive = h->final_dir < 0;
    h->start_state = (active_positive == start_positive) ? h->mask : 0;
    h->last_sw = sw & h->mask;
    h->phase = HM_SEEK;
    if ((sw & h->mask) == h->start_state)
        run(h, r, h->final_dir, p->fast, p);   /* cross the edge fast, then come back */
    else
        run(h, r, (int8_t)-h->final_dir, p->fast, p); /* reach the start side */
}

void homing_tick(homing_t *h, ramp_t *r, uint8_t sw, uint32_t acc)
{
    if (!homing_active(h) || h->phase == HM_RETURN)
        return;
    uint8_t now = sw & h->mask;
    if (now != h->last_sw) {
        h->last_sw = now;
        if (h->moving && !h->edge) {
            h->edge = true;
            /* the home position is the switch's boundary step, the last one still active,
             * whichever way the edge was crossed: so every method agrees on it */
            h->edge_pos = now ? r->pos : r->pos - r->dir;
            ramp_stop(r, acc);
        }
    }
}

void homing_poll(homing_t *h, ramp_t *r, uint8_t sw, const homing_params_t *p)
{
    if (!homing_active(h))
        return;
    if (h->phase == HM_RETURN) {
        if (ramp_idle(r))
            h->phase = HM_DONE;
        return;
    }
    if (h->moving && !h->edge) {
        int32_t gone = r->pos - h->phase_start;
        if (gone < 0)
            gone = -gone;
        if (gone > h->max_travel) { /* no edge where one must be: switch or wiring fault */
            ramp_stop(r, p->acc);
            h->phase = HM_ERROR;
        }
        return;
    }
    if (!ramp_idle(r))
        return; /* still braking after the edge */
    h->moving = false;
    uint8_t now = sw & h->mask;
    switch (h->phase) {
    case HM_SEEK:
        if (now == h->start_state) {
            h->phase = HM_FINAL;
            run(h, r, h->final_dir, p->slow, p);
        } else {
            h->phase = HM_BACK; /* crossed the edge fast: return to the start side */
            run(h, r, (int8_t)-h->final_dir, p->fast, p);
        }
        break;
    case HM_BACK:
        h->phase = HM_FINAL;
        run(h, r, h->final_dir, p->slow, p);
        break;
    case HM_FINAL:
        ramp_set_position(r, r->pos - h->edge_pos + p->home_offset);
        h->phase = HM_RETURN; /* back to the home position, slowly */
        ramp_move_to(r, p->home_offset, p->slow, p->acc, p->acc);
        break;
    case HM_RETURN:
        h->phase = HM_DONE;
        break;
    default: break;
    }
}

void homing_interrupt(homing_t *h, ramp_t *r, uint32_t dec)
{
    if (!homing_active(h))
        return;
    ramp_stop(r, dec);
    h->moving = false;
    h->phase = HM_INTERRUPTED;
}
