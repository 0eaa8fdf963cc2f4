/* regs_iwdg.h -- STM32F405 independent watchdog (RM0090 section 21). */
#ifndef REGS_IWDG_H
#define REGS_IWDG_H

#include <stdint.h>

typedef struct {
    volatile uint32_t KR, PR, RLR, SR;
} iwdg_regs_t;
#define IWDG ((iwdg_regs_t *)0x40003000u)
#define IWDG_KEY_UNLOCK 0x5555u
#define IWDG_KEY_START 0xCCCCu
#define IWDG_KEY_REFRESH 0xAAAAu

#endif
