/* exti.h -- external interrupt lines for the switch and interlock inputs. */
#ifndef EXTI_H
#define EXTI_H

#include "regs_gpio.h"

typedef void (*exti_handler_t)(void);

/* Routes pin `pin` of `port` to EXTI line `pin`, both edges, and calls `handler`
 * at the real-time priority on every edge. */
void exti_attach(gpio_regs_t *port, unsigned pin, exti_handler_t handler);

#endif
