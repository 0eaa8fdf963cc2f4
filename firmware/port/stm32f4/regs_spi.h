/* regs_spi.h -- STM32F405 SPI (RM0090 section 28): SPI1, the ADC's bus. */
#ifndef REGS_SPI_H
#define REGS_SPI_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t CR1, CR2, SR, DR, CRCPR, RXCRCR, TXCRCR, I2SCFGR, I2SPR;
} spi_regs_t;
#define SPI1 ((spi_regs_t *)0x40013000u)

#define SPI_CR1_CPHA (1u << 0)
#define SPI_CR1_MSTR (1u << 2)
#define SPI_CR1_BR_SHIFT 3u   /* f_PCLK / 2^(BR+1) */
#define SPI_CR1_SPE (1u << 6)
#define SPI_CR1_SSI (1u << 8)
#define SPI_CR1_SSM (1u << 9)
#define SPI_SR_RXNE (1u << 0)
#define SPI_SR_TXE (1u << 1)
#define SPI_SR_BSY (1u << 7)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(spi_regs_t, SR) == 0x8, "spi_regs_t.SR offset");
_Static_assert(offsetof(spi_regs_t, DR) == 0xC, "spi_regs_t.DR offset");

#endif
