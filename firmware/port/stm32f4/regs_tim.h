/* regs_tim.h -- STM32F405 general-purpose and advanced timers (RM0090 sections
 * 17 and 18): TIM2 (32-bit time base and data-ready capture) and TIM1 (the ADC's
 * modulator clock). */
#ifndef REGS_TIM_H
#define REGS_TIM_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR, RCR;
    volatile uint32_t CCR1, CCR2, CCR3, CCR4, BDTR, DCR, DMAR, OR;
} tim_regs_t;
#define TIM1 ((tim_regs_t *)0x40010000u)
#define TIM2 ((tim_regs_t *)0x40000000u)

#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_ARPE (1u << 7)
#define TIM_DIER_CC3IE (1u << 3)
#define TIM_SR_CC3IF (1u << 3)
#define TIM_SR_CC3OF (1u << 11)
#define TIM_EGR_UG (1u << 0)
/* CCMR1, output compare channel 1 */
#define TIM_CCMR1_OC1PE (1u << 3)
#define TIM_CCMR1_OC1M_PWM1 (6u << 4)
/* CCMR2, input capture channel 3 */
#define TIM_CCMR2_CC3S_TI3 (1u << 0)
#define TIM_CCMR2_IC3F_SHIFT 4u
#define TIM_CCER_CC1E (1u << 0)
#define TIM_CCER_CC3E (1u << 8)
#define TIM_CCER_CC3P (1u << 9)
#define TIM_BDTR_MOE (1u << 15)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(tim_regs_t, CCMR2) == 0x1C, "tim_regs_t.CCMR2 offset");
_Static_assert(offsetof(tim_regs_t, CNT) == 0x24, "tim_regs_t.CNT offset");
_Static_assert(offsetof(tim_regs_t, CCR1) == 0x34, "tim_regs_t.CCR1 offset");
_Static_assert(offsetof(tim_regs_t, CCR3) == 0x3C, "tim_regs_t.CCR3 offset");
_Static_assert(offsetof(tim_regs_t, BDTR) == 0x44, "tim_regs_t.BDTR offset");
_Static_assert(offsetof(tim_regs_t, OR) == 0x50, "tim_regs_t.OR offset");

#endif
