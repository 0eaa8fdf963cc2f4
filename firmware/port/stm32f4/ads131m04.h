/* ads131m04.h -- the ADC's SPI command set (TI ADS131M04: four simultaneous
 * 24-bit delta-sigma channels, 24-bit SPI words, six words per frame). */
#ifndef ADS131M04_H
#define ADS131M04_H

#include <stdbool.h>
#include <stdint.h>

#define ADS_FRAME_BYTES 18u /* response/command, 4 channels, CRC: 6 words of 3 bytes */

/* OSR codes of the CLOCK register: 128 << code, except code 7 = 16256. */
#define ADS_OSR_CODES 8u
extern const uint16_t k_ads_osr[ADS_OSR_CODES];

/* Resets through SYNC/RESET and reads the ID register; true if an ADS131M04 answered. */
bool ads_init(void);
/* Enables all four channels at high resolution with the given OSR code. */
void ads_set_osr(unsigned code);
/* Reads one conversion frame; false if its CRC is wrong. */
bool ads_read(int32_t ch[4]);

#endif
