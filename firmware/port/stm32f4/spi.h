/* spi.h -- SPI1 master for the ADC: mode 1 (CPOL 0, CPHA 1), 8-bit transfers,
 * software chip select. */
#ifndef SPI_H
#define SPI_H

#include <stdint.h>

/* Clocks SPI1 at the fastest rate not above max_hz; returns the rate chosen. */
uint32_t spi_init(uint32_t pclk_hz, uint32_t max_hz);
/* One frame: CS low, n bytes out of tx (NULL: zeros) and into rx, CS high. */
void spi_frame(const uint8_t *tx, uint8_t *rx, unsigned n);

#endif
