/* regs_rcc.h -- STM32F405 reset and clock control, flash interface and power
 * controller (RM0090 sections 3, 5 and 7): the registers the clock set-up and
 * the peripheral clock enables use. */
#ifndef REGS_RCC_H
#define REGS_RCC_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t CR, PLLCFGR, CFGR, CIR;
    volatile uint32_t AHB1RSTR, AHB2RSTR, AHB3RSTR, reserved0;
    volatile uint32_t APB1RSTR, APB2RSTR, reserved1[2];
    volatile uint32_t AHB1ENR, AHB2ENR, AHB3ENR, reserved2;
    volatile uint32_t APB1ENR, APB2ENR, reserved3[2];
    volatile uint32_t AHB1LPENR, AHB2LPENR, AHB3LPENR, reserved4;
    volatile uint32_t APB1LPENR, APB2LPENR, reserved5[2];
    volatile uint32_t BDCR, CSR;
} rcc_regs_t;
#define RCC ((rcc_regs_t *)0x40023800u)

#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)

#define RCC_PLLCFGR_PLLM_SHIFT 0u
#define RCC_PLLCFGR_PLLN_SHIFT 6u
#define RCC_PLLCFGR_PLLP_SHIFT 16u /* 0: /2, 1: /4, 2: /6, 3: /8 */
#define RCC_PLLCFGR_PLLSRC_HSE (1u << 22)
#define RCC_PLLCFGR_PLLQ_SHIFT 24u

#define RCC_CFGR_SW_MASK 0x3u
#define RCC_CFGR_SW_PLL 0x2u
#define RCC_CFGR_SWS_SHIFT 2u
#define RCC_CFGR_SWS_PLL (0x2u << RCC_CFGR_SWS_SHIFT)
#define RCC_CFGR_SWS_MASK (0x3u << RCC_CFGR_SWS_SHIFT)
#define RCC_CFGR_HPRE_DIV1 (0x0u << 4)
#define RCC_CFGR_PPRE1_DIV4 (0x5u << 10)
#define RCC_CFGR_PPRE2_DIV2 (0x4u << 13)

#define RCC_AHB1ENR_GPIOAEN (1u << 0)
#define RCC_AHB1ENR_GPIOBEN (1u << 1)
#define RCC_AHB1ENR_GPIOCEN (1u << 2)
#define RCC_AHB1ENR_GPIODEN (1u << 3)

#define RCC_APB1ENR_TIM2EN (1u << 0)
#define RCC_APB1ENR_CAN1EN (1u << 25)
#define RCC_APB1ENR_PWREN (1u << 28)

#define RCC_APB2ENR_TIM1EN (1u << 0)
#define RCC_APB2ENR_USART1EN (1u << 4)
#define RCC_APB2ENR_SPI1EN (1u << 12)
#define RCC_APB2ENR_SYSCFGEN (1u << 14)

#define RCC_CSR_LSION (1u << 0)

/* Flash interface */
typedef struct {
    volatile uint32_t ACR, KEYR, OPTKEYR, SR, CR, OPTCR;
} flash_regs_t;
#define FLASH_IF ((flash_regs_t *)0x40023C00u)
#define FLASH_ACR_LATENCY_5WS 5u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

/* Power controller */
typedef struct {
    volatile uint32_t CR, CSR;
} pwr_regs_t;
#define PWR ((pwr_regs_t *)0x40007000u)
#define PWR_CR_VOS_SCALE1 (1u << 14)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(rcc_regs_t, AHB1ENR) == 0x30, "rcc_regs_t.AHB1ENR offset");
_Static_assert(offsetof(rcc_regs_t, APB1ENR) == 0x40, "rcc_regs_t.APB1ENR offset");
_Static_assert(offsetof(rcc_regs_t, APB2ENR) == 0x44, "rcc_regs_t.APB2ENR offset");
_Static_assert(offsetof(rcc_regs_t, CSR) == 0x74, "rcc_regs_t.CSR offset");

#endif
