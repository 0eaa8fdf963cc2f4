/* irq.h -- interrupt numbers, priorities and the core's critical sections.
 *
 * Priorities (lower is more urgent):
 *   0  USART1       byte in / byte out only; never masked, so no SLCAN byte is lost
 *                   while the core holds a critical section
 *   1  SysTick      step tick;  TIM2 ADC data-ready;  EXTI switches and interlock
 *                   (one level: a conversion latches positions no tick can change)
 *   2  CAN1         receive FIFO 0, transmit mailboxes
 * hal_irq_save() masks level 1 and below (BASEPRI), everything the core shares
 * state with. */
#ifndef IRQ_H
#define IRQ_H

#include <stdint.h>

enum {
    IRQ_EXTI0 = 6, IRQ_EXTI1 = 7, IRQ_EXTI2 = 8, IRQ_EXTI3 = 9, IRQ_EXTI4 = 10,
    IRQ_CAN1_TX = 19, IRQ_CAN1_RX0 = 20, IRQ_CAN1_RX1 = 21, IRQ_CAN1_SCE = 22,
    IRQ_EXTI9_5 = 23, IRQ_TIM2 = 28, IRQ_USART1 = 37, IRQ_EXTI15_10 = 40,
    IRQ_COUNT = 82,
};

#define IRQ_PRIO_UART 0u
#define IRQ_PRIO_REALTIME 1u
#define IRQ_PRIO_CAN 2u

/* Priority grouping (all bits preempt), every interrupt at the CAN level. */
void irq_init(void);
void irq_enable(unsigned irq, unsigned prio);
void irq_disable(unsigned irq);
void irq_set_systick_prio(unsigned prio);

#endif
