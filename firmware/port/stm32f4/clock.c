/* clock.c -- system clock set-up.
 *
 * HSE 8 MHz / M 4 = 2 MHz PLL input; x N 168 = 336 MHz VCO; / P 2 = 168 MHz core,
 * / Q 7 = 48 MHz for USB.  AHB /1, APB1 /4 = 42 MHz (CAN1), APB2 /2 = 84 MHz
 * (USART1, SPI1); the timers on each bus run at twice its clock.  Every wait for
 * the hardware is bounded, so a missing crystal or a machine without an RCC
 * model (QEMU's netduinoplus2, whose RCC reads as zero and whose core runs at a
 * fixed 168 MHz) still boots; clock_info() says which case happened. */
#include "clock.h"

#include <stdbool.h>

#include "board.h"
#include "regs_core.h"
#include "regs_rcc.h"

#define HSI_HZ 16000000u
#define PLL_INPUT_HZ 2000000u
#define PLL_N 168u
#define PLL_Q 7u
_Static_assert(BOARD_HSE_HZ % PLL_INPUT_HZ == 0, "BOARD_HSE_HZ must be a multiple of the 2 MHz PLL input");
/* Time-outs in core cycles at the 16 MHz the chip runs on until the PLL takes over */
#define HSE_TIMEOUT_CYCLES 80000u  /* 5 ms; the crystal starts in ~2 ms */
#define PLL_TIMEOUT_CYCLES 32000u  /* 2 ms; the PLL locks in ~0.2 ms */
#define SW_TIMEOUT_CYCLES 16000u

static clock_info_t s_info;

/* Waits until (reg & mask) == want, at most `cycles` core cycles counted by SysTick. */
static bool wait_bits(volatile uint32_t *reg, uint32_t mask, uint32_t want, uint32_t cycles)
{
    SYSTICK->CTRL = 0;
    SYSTICK->LOAD = SYSTICK_MAX;
    SYSTICK->VAL = 0;
    SYSTICK->CTRL = SYSTICK_CTRL_CLKSOURCE_CPU | SYSTICK_CTRL_ENABLE;
    uint32_t start = SYSTICK->VAL;
    bool ok;
    for (;;) {
        if ((ok = (*reg & mask) == want) || ((start - SYSTICK->VAL) & SYSTICK_MAX) > cycles)
            break;
    }
    SYSTICK->CTRL = 0;
    return ok;
}

/* Bus clocks that follow from a core clock with the fixed prescalers. */
static void derive(uint32_t core_hz, clock_source_t src)
{
    s_info.core_hz = core_hz;
    s_info.apb1_hz = core_hz / 4u;
    s_info.apb2_hz = core_hz / 2u;
    s_info.apb2_timer_hz = core_hz;
    s_info.source = src;
}

/* Brings the chip from the 16 MHz HSI to 168 MHz on the PLL, falling back step by step. */
void clock_init(void)
{
    /* 5 wait states are right for 150..168 MHz at 2.7..3.6 V; set before speeding up */
    FLASH_IF->ACR = FLASH_ACR_LATENCY_5WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    RCC->APB1ENR |= RCC_APB1ENR_PWREN;
    PWR->CR |= PWR_CR_VOS_SCALE1;
    RCC->CR |= RCC_CR_HSEON;
    bool hse = wait_bits(&RCC->CR, RCC_CR_HSERDY, RCC_CR_HSERDY, HSE_TIMEOUT_CYCLES);
    if (!hse)
        RCC->CR &= ~RCC_CR_HSEON;
    uint32_t m = (hse ? BOARD_HSE_HZ : HSI_HZ) / PLL_INPUT_HZ;
    RCC->CFGR = RCC_CFGR_HPRE_DIV1 | RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2; /* still on HSI */
    RCC->PLLCFGR = (m << RCC_PLLCFGR_PLLM_SHIFT) | (PLL_N << RCC_PLLCFGR_PLLN_SHIFT) |
                   (0u << RCC_PLLCFGR_PLLP_SHIFT) | (hse ? RCC_PLLCFGR_PLLSRC_HSE : 0u) |
                   (PLL_Q << RCC_PLLCFGR_PLLQ_SHIFT);
    RCC->CR |= RCC_CR_PLLON;
    bool pll = wait_bits(&RCC->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY, PLL_TIMEOUT_CYCLES);
    if (pll) {
        RCC->CFGR = (RCC->CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
        pll = wait_bits(&RCC->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL, SW_TIMEOUT_CYCLES);
    }
    if (pll)
        derive(BOARD_SYSCLK_HZ, hse ? CLOCK_PLL_HSE : CLOCK_PLL_HSI);
    else if ((RCC->CR & RCC_CR_HSIRDY) == 0)
        derive(BOARD_SYSCLK_HZ, CLOCK_FIXED); /* silicon always reads HSIRDY here: no RCC */
    else
        derive(HSI_HZ, CLOCK_HSI_ONLY);
}

/* The clocks clock_init() achieved. */
const clock_info_t *clock_info(void) { return &s_info; }
