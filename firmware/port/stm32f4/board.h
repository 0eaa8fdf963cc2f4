/* board.h -- the controller board: an STM32F405RG (LQFP64) with an 8 MHz crystal,
 * four step/dir stepper drivers, an ADS131M04-class ADC behind an 8-stage
 * transimpedance amplifier, a shutter driver, the safety interlock, a CAN
 * transceiver and a USB-serial link.  Every pin the firmware uses is here, and
 * only here; docs/hardware.md has the same table with the wiring.
 *
 *   pin    function                    direction / mode       level meaning
 *   PA0    axis 1 home switch          in, pull-up, EXTI0     high = active
 *   PA1    axis 2 home switch          in, pull-up, EXTI1     high = active
 *   PA2    axis 3 home switch          in, pull-up, EXTI2     high = active
 *   PA3    axis 4 home switch          in, pull-up, EXTI3     high = active
 *   PA4    ADC chip select             out                    low = selected
 *   PA5    ADC SCLK (SPI1)             AF5
 *   PA6    ADC DOUT -> MISO (SPI1)     AF5
 *   PA7    ADC DIN <- MOSI (SPI1)      AF5
 *   PA8    ADC CLKIN (TIM1_CH1 PWM)    AF1
 *   PA9    USART1 TX -> USB-serial RX  AF7                    SLCAN link
 *   PA10   USART1 RX <- USB-serial TX  AF7, pull-up
 *   PA11/12  USB FS (ROM DFU bootloader only)
 *   PA13/14  SWD (SWDIO, SWCLK)
 *   PA15   axis 4 positive limit       in, pull-up, EXTI15    high = active
 *   PB3    lamp ready                  in, pull-up            low = ready
 *   PB4    axis 2 negative limit       in, pull-up, EXTI4     high = active
 *   PB5    ADC SYNC/RESET              out                    low pulse = sync, long low = reset
 *   PB6    axis 2 positive limit       in, pull-up, EXTI6     high = active
 *   PB7    axis 4 negative limit       in, pull-up, EXTI7     high = active
 *   PB8    CAN1 RX <- transceiver RXD  AF9, pull-up
 *   PB9    CAN1 TX -> transceiver TXD  AF9
 *   PB10   ADC DRDY (TIM2_CH3 capture) AF1, pull-up           falling edge = data ready
 *   PB11   safety interlock loop       in, pull-up, EXTI11    low = loop closed
 *   PB12..15  axis 1..4 driver enable  out                    low = enabled (nEN)
 *   PC0..3    axis 1..4 STEP           out                    rising edge = one step
 *   PC4..7    axis 1..4 DIR            out                    high = forward
 *   PC8..10   TIA gain select G0..G2   out                    binary stage 0..7
 *   PC11   shutter driver              out                    high = open
 *   PC12   status LED                  out                    high = on
 *
 * Switches are normally-closed contacts to ground with the pull-up on the MCU:
 * a broken wire reads as "active" (limit hit, interlock open), the safe side.
 * Outputs come up at reset as inputs; external pull resistors hold the drivers
 * disabled (nEN pulled up), the shutter closed (pulled down) and STEP low. */
#ifndef BOARD_H
#define BOARD_H

#include "regs_gpio.h"

#define BOARD_HSE_HZ 8000000u        /* crystal on OSC_IN/OSC_OUT (PH0/PH1) */
#define BOARD_SYSCLK_HZ 168000000u   /* PLL target: the STM32F405's maximum */
#define BOARD_NODE_ID 0x10u          /* CANopen node-ID (DESIGN.md section 4) */
#define BOARD_SLCAN_BAUD 921600u     /* USB-serial link; 1 Mbit/s CAN fixed */

/* One pin: port and number. */
typedef struct {
    gpio_regs_t *port;
    uint8_t pin;
} board_pin_t;

/* --- stepper drivers (one port each for STEP, DIR and EN: single BSRR writes) */
#define BOARD_STEP_PORT GPIOC
#define BOARD_STEP_PIN(axis) (0u + (axis))   /* PC0..PC3 */
#define BOARD_DIR_PORT GPIOC
#define BOARD_DIR_PIN(axis) (4u + (axis))    /* PC4..PC7 */
#define BOARD_EN_PORT GPIOB
#define BOARD_EN_PIN(axis) (12u + (axis))    /* PB12..PB15, active low */

/* --- switches: home on every axis, limits on the swivel (2) and elevation (4) */
#define BOARD_SWITCH_NONE {0, 0}
#define BOARD_HOME_PINS {{GPIOA, 0}, {GPIOA, 1}, {GPIOA, 2}, {GPIOA, 3}}
#define BOARD_NEG_LIMIT_PINS {BOARD_SWITCH_NONE, {GPIOB, 4}, BOARD_SWITCH_NONE, {GPIOB, 7}}
#define BOARD_POS_LIMIT_PINS {BOARD_SWITCH_NONE, {GPIOB, 6}, BOARD_SWITCH_NONE, {GPIOA, 15}}

/* --- shutter and safety inputs */
#define BOARD_SHUTTER_PORT GPIOC
#define BOARD_SHUTTER_PIN 11u
#define BOARD_INTERLOCK_PORT GPIOB
#define BOARD_INTERLOCK_PIN 11u
#define BOARD_LAMP_READY_PORT GPIOB
#define BOARD_LAMP_READY_PIN 3u
#define BOARD_LED_PORT GPIOC
#define BOARD_LED_PIN 12u

/* --- transimpedance amplifier gain select (to the 74HC238 decoder driving the reed relays, docs/hardware.md) */
#define BOARD_GAIN_PORT GPIOC
#define BOARD_GAIN_SHIFT 8u                  /* PC8..PC10 = G0..G2 */

/* --- ADC (ADS131M04 class) */
#define BOARD_ADC_CS_PORT GPIOA
#define BOARD_ADC_CS_PIN 4u
#define BOARD_ADC_SPI_PORT GPIOA             /* PA5 SCK, PA6 MISO, PA7 MOSI, AF5 */
#define BOARD_ADC_SCK_PIN 5u
#define BOARD_ADC_MISO_PIN 6u
#define BOARD_ADC_MOSI_PIN 7u
#define BOARD_ADC_SPI_AF 5u
#define BOARD_ADC_CLKIN_PORT GPIOA           /* TIM1_CH1 */
#define BOARD_ADC_CLKIN_PIN 8u
#define BOARD_ADC_CLKIN_AF 1u
#define BOARD_ADC_SYNC_PORT GPIOB
#define BOARD_ADC_SYNC_PIN 5u
#define BOARD_ADC_DRDY_PORT GPIOB            /* TIM2_CH3 */
#define BOARD_ADC_DRDY_PIN 10u
#define BOARD_ADC_DRDY_AF 1u
#define BOARD_ADC_DET_CHANNEL 0u             /* ADC channel of the detector TIA */
#define BOARD_ADC_REF_CHANNEL 1u             /* ADC channel of the lamp reference */

/* --- links */
#define BOARD_UART_PORT GPIOA                /* USART1: PA9 TX, PA10 RX, AF7 */
#define BOARD_UART_TX_PIN 9u
#define BOARD_UART_RX_PIN 10u
#define BOARD_UART_AF 7u
#define BOARD_CAN_PORT GPIOB                 /* CAN1: PB8 RX, PB9 TX, AF9 */
#define BOARD_CAN_RX_PIN 8u
#define BOARD_CAN_TX_PIN 9u
#define BOARD_CAN_AF 9u

#endif
