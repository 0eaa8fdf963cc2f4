/* regs_core.h -- Cortex-M4 core peripherals used by the port: SCB, SysTick, NVIC,
 * FPU access.  Written from the ARMv7-M Architecture Reference Manual; only the
 * registers and bits this port touches. */
#ifndef REGS_CORE_H
#define REGS_CORE_H

#include <stddef.h>
#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(addr))

/* System control block */
typedef struct {
    volatile uint32_t CPUID, ICSR, VTOR, AIRCR, SCR, CCR;
    volatile uint8_t SHPR[12]; /* system handler priorities, exceptions 4..15 */
    volatile uint32_t SHCSR, CFSR, HFSR, DFSR, MMFAR, BFAR, AFSR;
} scb_regs_t;
#define SCB ((scb_regs_t *)0xE000ED00u)
#define SCB_AIRCR_VECTKEY (0x05FAu << 16)
#define SCB_AIRCR_PRIGROUP_SHIFT 8u
#define SCB_AIRCR_SYSRESETREQ (1u << 2)
#define SCB_SHPR_SYSTICK 11u      /* SHPR index of exception 15 */
#define SCB_CPACR REG32(0xE000ED88u)
#define SCB_CPACR_CP10_CP11_FULL (0xFu << 20)

/* SysTick: 24-bit down-counter on the core clock */
typedef struct {
    volatile uint32_t CTRL, LOAD, VAL, CALIB;
} systick_regs_t;
#define SYSTICK ((systick_regs_t *)0xE000E010u)
#define SYSTICK_CTRL_ENABLE (1u << 0)
#define SYSTICK_CTRL_TICKINT (1u << 1)
#define SYSTICK_CTRL_CLKSOURCE_CPU (1u << 2)
#define SYSTICK_MAX 0x00FFFFFFu

/* Nested vectored interrupt controller */
#define NVIC_ISER(n) REG32(0xE000E100u + 4u * (n))
#define NVIC_ICER(n) REG32(0xE000E180u + 4u * (n))
#define NVIC_ICPR(n) REG32(0xE000E280u + 4u * (n))
#define NVIC_IPR8(irq) (*(volatile uint8_t *)(0xE000E400u + (irq)))
#define NVIC_PRIO_BITS 4u /* STM32F4 implements the upper four priority bits */

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(scb_regs_t, VTOR) == 0x8, "scb_regs_t.VTOR offset");
_Static_assert(offsetof(scb_regs_t, AIRCR) == 0xC, "scb_regs_t.AIRCR offset");
_Static_assert(offsetof(scb_regs_t, SHPR) == 0x18, "scb_regs_t.SHPR offset");
_Static_assert(offsetof(scb_regs_t, SHCSR) == 0x24, "scb_regs_t.SHCSR offset");
_Static_assert(offsetof(scb_regs_t, CFSR) == 0x28, "scb_regs_t.CFSR offset");

#endif
