/* regs_gpio.h -- STM32F405 GPIO ports, system configuration controller (EXTI
 * line routing) and external interrupt controller (RM0090 sections 8, 9, 12). */
#ifndef REGS_GPIO_H
#define REGS_GPIO_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR;
    volatile uint32_t AFR[2];
} gpio_regs_t;
#define GPIOA ((gpio_regs_t *)0x40020000u)
#define GPIOB ((gpio_regs_t *)0x40020400u)
#define GPIOC ((gpio_regs_t *)0x40020800u)
#define GPIOD ((gpio_regs_t *)0x40020C00u)

#define GPIO_MODE_INPUT 0u
#define GPIO_MODE_OUTPUT 1u
#define GPIO_MODE_AF 2u
#define GPIO_MODE_ANALOG 3u
#define GPIO_PULL_NONE 0u
#define GPIO_PULL_UP 1u
#define GPIO_PULL_DOWN 2u
#define GPIO_SPEED_LOW 0u
#define GPIO_SPEED_HIGH 2u
#define GPIO_SPEED_VERY_HIGH 3u

typedef struct {
    volatile uint32_t MEMRMP, PMC;
    volatile uint32_t EXTICR[4]; /* four bits per line: 0 port A, 1 port B, 2 port C, ... */
    volatile uint32_t reserved[2];
    volatile uint32_t CMPCR;
} syscfg_regs_t;
#define SYSCFG ((syscfg_regs_t *)0x40013800u)

typedef struct {
    volatile uint32_t IMR, EMR, RTSR, FTSR, SWIER, PR;
} exti_regs_t;
#define EXTI ((exti_regs_t *)0x40013C00u)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(gpio_regs_t, IDR) == 0x10, "gpio_regs_t.IDR offset");
_Static_assert(offsetof(gpio_regs_t, BSRR) == 0x18, "gpio_regs_t.BSRR offset");
_Static_assert(offsetof(gpio_regs_t, AFR) == 0x20, "gpio_regs_t.AFR offset");
_Static_assert(offsetof(syscfg_regs_t, EXTICR) == 0x08, "syscfg_regs_t.EXTICR offset");
_Static_assert(offsetof(syscfg_regs_t, CMPCR) == 0x20, "syscfg_regs_t.CMPCR offset");
_Static_assert(offsetof(exti_regs_t, PR) == 0x14, "exti_regs_t.PR offset");

#endif
