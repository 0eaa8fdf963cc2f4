/* exti.c -- EXTI line routing and the interrupt handlers of lines 0..15. */
#include "exti.h"

#include "irq.h"
#include "regs_rcc.h"
#include "vectors.h"

static exti_handler_t s_handler[16];

/* NVIC interrupt of an EXTI line: lines 0..4 have their own, 5..9 and 10..15 share. */
static unsigned line_irq(unsigned line)
{
    if (line <= 4u)
        return IRQ_EXTI0 + line;
    return line <= 9u ? IRQ_EXTI9_5 : IRQ_EXTI15_10;
}

/* Routes a pin to its EXTI line on both edges and enables the line's interrupt. */
void exti_attach(gpio_regs_t *port, unsigned pin, exti_handler_t handler)
{
    RCC->APB2ENR |= RCC_APB2ENR_SYSCFGEN;
    (void)RCC->APB2ENR;
    unsigned port_index = ((uint32_t)port - (uint32_t)GPIOA) / 0x400u;
    volatile uint32_t *cr = &SYSCFG->EXTICR[pin >> 2];
    unsigned shift = 4u * (pin & 3u);
    *cr = (*cr & ~(0xFu << shift)) | (port_index << shift);
    s_handler[pin] = handler;
    uint32_t bit = 1u << pin;
    EXTI->RTSR |= bit;
    EXTI->FTSR |= bit;
    EXTI->PR = bit;
    EXTI->IMR |= bit;
    irq_enable(line_irq(pin), IRQ_PRIO_REALTIME);
}

/* Clears and serves the pending lines in `lines`. */
static void serve(uint32_t lines)
{
    uint32_t pending = EXTI->PR & lines;
    EXTI->PR = pending;
    for (unsigned line = 0; pending; line++, pending >>= 1)
        if ((pending & 1u) && s_handler[line])
            s_handler[line]();
}

/* EXTI line 0. */
void EXTI0_IRQHandler(void) { serve(1u << 0); }
/* EXTI line 1. */
void EXTI1_IRQHandler(void) { serve(1u << 1); }
/* EXTI line 2. */
void EXTI2_IRQHandler(void) { serve(1u << 2); }
/* EXTI line 3. */
void EXTI3_IRQHandler(void) { serve(1u << 3); }
/* EXTI line 4. */
void EXTI4_IRQHandler(void) { serve(1u << 4); }
/* EXTI lines 5..9. */
void EXTI9_5_IRQHandler(void) { serve(0x03E0u); }
/* EXTI lines 10..15. */
void EXTI15_10_IRQHandler(void) { serve(0xFC00u); }
