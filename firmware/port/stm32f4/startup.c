/* startup.c -- vector table, reset and fault handlers (linker symbols from
 * gonio-fw.ld). */
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "irq.h"
#include "regs_core.h"
#include "vectors.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _sstack[], _estack[];

#define STACK_PAINT 0x5354414Bu /* "STAK": words never written show the stack's high-water mark */

typedef void (*vector_t)(void);

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Woverride-init"
/* 16 core exceptions + 82 STM32F405 interrupts; unused ones go to Default_Handler. */
__attribute__((section(".isr_vector"), used)) static const vector_t k_vectors[16 + IRQ_COUNT] = {
    [0 ... 16 + IRQ_COUNT - 1] = Default_Handler,
    [0] = (vector_t)(uintptr_t)_estack,
    [1] = Reset_Handler,
    [3] = HardFault_Handler,
    [4] = HardFault_Handler, /* MemManage, BusFault, UsageFault escalate when disabled */
    [5] = HardFault_Handler,
    [6] = HardFault_Handler,
    [15] = SysTick_Handler,
    [16 + IRQ_EXTI0] = EXTI0_IRQHandler,
    [16 + IRQ_EXTI1] = EXTI1_IRQHandler,
    [16 + IRQ_EXTI2] = EXTI2_IRQHandler,
    [16 + IRQ_EXTI3] = EXTI3_IRQHandler,
    [16 + IRQ_EXTI4] = EXTI4_IRQHandler,
    [16 + IRQ_CAN1_TX] = CAN1_TX_IRQHandler,
    [16 + IRQ_CAN1_RX0] = CAN1_RX0_IRQHandler,
    [16 + IRQ_EXTI9_5] = EXTI9_5_IRQHandler,
    [16 + IRQ_TIM2] = TIM2_IRQHandler,
    [16 + IRQ_USART1] = USART1_IRQHandler,
    [16 + IRQ_EXTI15_10] = EXTI15_10_IRQHandler,
};
#pragma GCC diagnostic pop

/* Fills the unused stack below the present stack pointer with STACK_PAINT. */
static void paint_stack(void)
{
    uint32_t *sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *p = _sstack; p < sp - 16; p++)
        *p = STACK_PAINT;
}

/* Power-on: FPU on, .data copied, .bss zeroed, stack painted, the vector table in
 * flash, main(). */
void Reset_Handler(void)
{
    SCB_CPACR |= SCB_CPACR_CP10_CP11_FULL;
    paint_stack();
    __asm volatile("dsb\n\tisb" ::: "memory");
    memcpy(_sdata, _sidata, (size_t)((uintptr_t)_edata - (uintptr_t)_sdata));
    memset(_sbss, 0, (size_t)((uintptr_t)_ebss - (uintptr_t)_sbss));
    SCB->VTOR = (uint32_t)(uintptr_t)k_vectors;
    main();
    HardFault_Handler();
}

/* Outputs to their safe state: drivers disabled, shutter closed. */
static void safe_outputs(void)
{
    uint32_t en = 0;
    for (unsigned a = 0; a < 4; a++)
        en |= 1u << BOARD_EN_PIN(a);
    BOARD_EN_PORT->BSRR = en;
    BOARD_SHUTTER_PORT->BSRR = 1u << (BOARD_SHUTTER_PIN + 16u);
}

/* A fault: make the rig safe and restart (the host sees a new boot-up). */
void HardFault_Handler(void)
{
    __asm volatile("cpsid i" ::: "memory");
    safe_outputs();
    SCB->AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
    for (;;) {
    }
}

/* An interrupt nobody enabled: treated as a fault. */
void Default_Handler(void) { HardFault_Handler(); }
