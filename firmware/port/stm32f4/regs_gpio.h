/* regs_gpio.h -- STM32F405 GPIO ports, system configuration controller (EXTI
 * line routing) and external interrupt controller (RM0090 sections 8, 9, 12). */
#ifndef REGS_GPIO_H
#define REGS_GPIO_H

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

#endif
