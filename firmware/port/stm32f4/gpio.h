/* gpio.h -- pin configuration and the board's pin set-up (pin map in board.h). */
#ifndef GPIO_H
#define GPIO_H

#include <stdbool.h>
#include <stdint.h>

#include "regs_gpio.h"

void gpio_output(gpio_regs_t *port, unsigned pin, bool level);
void gpio_input(gpio_regs_t *port, unsigned pin, unsigned pull);
void gpio_alternate(gpio_regs_t *port, unsigned pin, unsigned af, unsigned pull, unsigned speed);
static inline void gpio_write(gpio_regs_t *port, unsigned pin, bool level)
{
    port->BSRR = level ? (1u << pin) : (1u << (pin + 16u));
}
static inline bool gpio_read(const gpio_regs_t *port, unsigned pin) { return (port->IDR >> pin) & 1u; }
/* Clocks the GPIO ports and puts every output of board.h in its safe state. */
void gpio_board_init(void);

#endif
