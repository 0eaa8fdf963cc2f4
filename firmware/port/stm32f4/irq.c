/* irq.c -- NVIC set-up and the core's critical sections (hal.h). */
#include "irq.h"

#include "hal.h"
#include "regs_core.h"

#define PRIO_FIELD(p) ((uint8_t)((p) << (8u - NVIC_PRIO_BITS)))

/* Four preemption bits, no sub-priority; every interrupt starts at the CAN level. */
void irq_init(void)
{
    SCB->AIRCR = SCB_AIRCR_VECTKEY | (3u << SCB_AIRCR_PRIGROUP_SHIFT); /* 4 preemption bits */
    for (unsigned i = 0; i < IRQ_COUNT; i++)
        NVIC_IPR8(i) = PRIO_FIELD(IRQ_PRIO_CAN);
}

/* Sets an interrupt's priority, clears a stale pending bit and enables it. */
void irq_enable(unsigned irq, unsigned prio)
{
    NVIC_IPR8(irq) = PRIO_FIELD(prio);
    NVIC_ICPR(irq >> 5) = 1u << (irq & 31u);
    NVIC_ISER(irq >> 5) = 1u << (irq & 31u);
}

/* Disables an interrupt and waits until the NVIC has taken the change. */
void irq_disable(unsigned irq)
{
    NVIC_ICER(irq >> 5) = 1u << (irq & 31u);
    __asm volatile("dsb\n\tisb" ::: "memory");
}

/* Priority of the SysTick exception (the step tick). */
void irq_set_systick_prio(unsigned prio) { SCB->SHPR[SCB_SHPR_SYSTICK] = PRIO_FIELD(prio); }

/* Masks the step tick, data-ready, switch and CAN interrupts; returns the old mask. */
uint32_t hal_irq_save(void)
{
    uint32_t old;
    __asm volatile("mrs %0, basepri" : "=r"(old));
    __asm volatile("msr basepri_max, %0" ::"r"((uint32_t)PRIO_FIELD(IRQ_PRIO_REALTIME)) : "memory");
    return old;
}

/* Restores the mask hal_irq_save() returned (nesting-safe). */
void hal_irq_restore(uint32_t state) { __asm volatile("msr basepri, %0" ::"r"(state) : "memory"); }
