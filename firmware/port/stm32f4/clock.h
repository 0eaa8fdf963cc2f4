/* clock.h -- system clock set-up: 168 MHz from the PLL, buses at /1, /4, /2. */
#ifndef CLOCK_H
#define CLOCK_H

#include <stdint.h>

typedef enum {
    CLOCK_PLL_HSE,      /* PLL on the crystal: the normal case */
    CLOCK_PLL_HSI,      /* crystal did not start: PLL on the 16 MHz RC oscillator (+-1 %) */
    CLOCK_HSI_ONLY,     /* PLL did not lock: 16 MHz RC oscillator, everything slow */
    CLOCK_FIXED,        /* no RCC answers (an emulator): the machine's fixed clock */
} clock_source_t;

typedef struct {
    uint32_t core_hz;   /* HCLK: core, SysTick, AHB */
    uint32_t apb1_hz;   /* PCLK1: CAN1 */
    uint32_t apb2_hz;   /* PCLK2: USART1, SPI1 */
    uint32_t apb2_timer_hz; /* TIM1 kernel clock */
    clock_source_t source;
} clock_info_t;

/* Configures flash wait states, regulator, PLL and bus prescalers; never hangs. */
void clock_init(void);
const clock_info_t *clock_info(void);

#endif
