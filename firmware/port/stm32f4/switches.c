/* switches.c -- home and limit switches (hal_axis_switches), on EXTI.
 *
 * The step tick reads the levels; each edge interrupt also latches a switch that
 * became active, and the latch holds until the next hal_axis_switches() of that
 * axis, so a flag that passes between two ticks is still seen.  The EXTI lines
 * run at the step tick's priority: latch and read never interleave. */
#include "switches.h"

#include "board.h"
#include "exti.h"
#include "gpio.h"
#include "hal.h"

static const board_pin_t k_pins[3][4] = {BOARD_HOME_PINS, BOARD_NEG_LIMIT_PINS, BOARD_POS_LIMIT_PINS};
static const uint8_t k_bits[3] = {HAL_SW_HOME, HAL_SW_NEG_LIMIT, HAL_SW_POS_LIMIT};
static volatile uint8_t s_latched[4];

/* Switches of one axis active now (inputs read high when active). */
static uint8_t levels(unsigned axis)
{
    uint8_t v = 0;
    for (unsigned k = 0; k < 3; k++) {
        const board_pin_t *p = &k_pins[k][axis];
        if (p->port && gpio_read(p->port, p->pin))
            v |= k_bits[k];
    }
    return v;
}

/* Any switch edge: latch what is active on every axis. */
static void on_edge(void)
{
    for (unsigned a = 0; a < 4; a++)
        s_latched[a] |= levels(a);
}

/* Pulls up every switch input and attaches it to its EXTI line. */
void switches_init(void)
{
    for (unsigned k = 0; k < 3; k++)
        for (unsigned a = 0; a < 4; a++) {
            const board_pin_t *p = &k_pins[k][a];
            if (!p->port)
                continue;
            gpio_input(p->port, p->pin, GPIO_PULL_UP);
            exti_attach(p->port, p->pin, on_edge);
        }
}

/* Switches of one axis active now or since the last call (HAL_SW_* bits). */
uint8_t hal_axis_switches(uint8_t axis)
{
    axis &= 3u;
    uint32_t irq = hal_irq_save();
    uint8_t v = (uint8_t)(levels(axis) | s_latched[axis]);
    s_latched[axis] = 0;
    hal_irq_restore(irq);
    return v;
}
