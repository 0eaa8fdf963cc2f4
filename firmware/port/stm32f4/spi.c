/* spi.c -- SPI1 master (pins and chip select in board.h). */
#include "spi.h"

#include "board.h"
#include "gpio.h"
#include "regs_rcc.h"
#include "regs_spi.h"

#define POLL_LIMIT 1000u /* a byte takes 8 SPI clocks, at most a few hundred core cycles */

/* Pins, chip select high, SPI1 as master in mode 1 at the fastest allowed rate. */
uint32_t spi_init(uint32_t pclk_hz, uint32_t max_hz)
{
    RCC->APB2ENR |= RCC_APB2ENR_SPI1EN;
    (void)RCC->APB2ENR;
    gpio_output(BOARD_ADC_CS_PORT, BOARD_ADC_CS_PIN, true);
    gpio_alternate(BOARD_ADC_SPI_PORT, BOARD_ADC_SCK_PIN, BOARD_ADC_SPI_AF, GPIO_PULL_NONE, GPIO_SPEED_VERY_HIGH);
    gpio_alternate(BOARD_ADC_SPI_PORT, BOARD_ADC_MISO_PIN, BOARD_ADC_SPI_AF, GPIO_PULL_DOWN, GPIO_SPEED_VERY_HIGH);
    gpio_alternate(BOARD_ADC_SPI_PORT, BOARD_ADC_MOSI_PIN, BOARD_ADC_SPI_AF, GPIO_PULL_NONE, GPIO_SPEED_VERY_HIGH);
    unsigned br = 0;
    while (br < 7u && (pclk_hz >> (br + 1u)) > max_hz)
        br++;
    SPI1->CR1 = 0;
    SPI1->CR1 = SPI_CR1_MSTR | SPI_CR1_SSM | SPI_CR1_SSI | SPI_CR1_CPHA | (br << SPI_CR1_BR_SHIFT);
    SPI1->CR1 |= SPI_CR1_SPE;
    return pclk_hz >> (br + 1u);
}

/* Shifts one byte out and returns the byte shifted in. */
static uint8_t xfer(uint8_t out)
{
    unsigned n = POLL_LIMIT;
    while (!(SPI1->SR & SPI_SR_TXE) && --n) {
    }
    SPI1->DR = out;
    n = POLL_LIMIT;
    while (!(SPI1->SR & SPI_SR_RXNE) && --n) {
    }
    return (uint8_t)SPI1->DR;
}

/* One chip-select frame of n full-duplex bytes. */
void spi_frame(const uint8_t *tx, uint8_t *rx, unsigned n)
{
    gpio_write(BOARD_ADC_CS_PORT, BOARD_ADC_CS_PIN, false);
    for (unsigned i = 0; i < n; i++) {
        uint8_t b = xfer(tx ? tx[i] : 0u);
        if (rx)
            rx[i] = b;
    }
    unsigned guard = POLL_LIMIT;
    while ((SPI1->SR & SPI_SR_BSY) && --guard) {
    }
    gpio_write(BOARD_ADC_CS_PORT, BOARD_ADC_CS_PIN, true);
}
