/* gpio.c -- pin configuration and the board's pin set-up. */
#include "gpio.h"

#include "board.h"
#include "regs_rcc.h"

/* Sets the two-bit field of one pin in a mode/speed/pull register. */
static void set2(volatile uint32_t *reg, unsigned pin, unsigned value)
{
    *reg = (*reg & ~(3u << (2u * pin))) | ((value & 3u) << (2u * pin));
}

/* Push-pull output, driven to `level` before the pin leaves input mode. */
void gpio_output(gpio_regs_t *port, unsigned pin, bool level)
{
    gpio_write(port, pin, level);
    port->OTYPER &= ~(1u << pin);
    set2(&port->OSPEEDR, pin, GPIO_SPEED_HIGH);
    set2(&port->PUPDR, pin, GPIO_PULL_NONE);
    set2(&port->MODER, pin, GPIO_MODE_OUTPUT);
}

/* Digital input with the given pull resistor. */
void gpio_input(gpio_regs_t *port, unsigned pin, unsigned pull)
{
    set2(&port->PUPDR, pin, pull);
    set2(&port->MODER, pin, GPIO_MODE_INPUT);
}

/* Alternate function `af` (0..15) of a peripheral. */
void gpio_alternate(gpio_regs_t *port, unsigned pin, unsigned af, unsigned pull, unsigned speed)
{
    volatile uint32_t *afr = &port->AFR[pin >> 3];
    unsigned shift = 4u * (pin & 7u);
    *afr = (*afr & ~(0xFu << shift)) | ((af & 0xFu) << shift);
    port->OTYPER &= ~(1u << pin);
    set2(&port->OSPEEDR, pin, speed);
    set2(&port->PUPDR, pin, pull);
    set2(&port->MODER, pin, GPIO_MODE_AF);
}

/* Clocks the ports; drivers disabled, STEP/DIR low, shutter closed, gain 0, inputs pulled up. */
void gpio_board_init(void)
{
    RCC->AHB1ENR |= RCC_AHB1ENR_GPIOAEN | RCC_AHB1ENR_GPIOBEN | RCC_AHB1ENR_GPIOCEN | RCC_AHB1ENR_GPIODEN;
    (void)RCC->AHB1ENR; /* two AHB cycles before the first port access */
    for (unsigned a = 0; a < 4; a++) {
        gpio_output(BOARD_EN_PORT, BOARD_EN_PIN(a), true);   /* drivers disabled */
        gpio_output(BOARD_STEP_PORT, BOARD_STEP_PIN(a), false);
        gpio_output(BOARD_DIR_PORT, BOARD_DIR_PIN(a), false);
    }
    gpio_output(BOARD_SHUTTER_PORT, BOARD_SHUTTER_PIN, false); /* closed */
    gpio_output(BOARD_LED_PORT, BOARD_LED_PIN, false);
    for (unsigned g = 0; g < 3; g++)
        gpio_output(BOARD_GAIN_PORT, BOARD_GAIN_SHIFT + g, false);
    gpio_input(BOARD_INTERLOCK_PORT, BOARD_INTERLOCK_PIN, GPIO_PULL_UP);
    gpio_input(BOARD_LAMP_READY_PORT, BOARD_LAMP_READY_PIN, GPIO_PULL_UP);
}
