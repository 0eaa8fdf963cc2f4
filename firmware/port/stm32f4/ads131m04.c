/* ads131m04.c -- ADS131M04 commands over SPI1.
 *
 * Every frame is six 24-bit words.  The device answers a command in the first
 * word of the next frame; a data frame carries the STATUS word, the four channel
 * results (two's complement, MSB first) and a CRC-16-CCITT (0x1021, seed 0xFFFF)
 * over everything before it. */
#include "ads131m04.h"

#include "board.h"
#include "gpio.h"
#include "spi.h"
#include "timer_us.h"

#define CMD_NULL 0x0000u
#define CMD_RREG(addr, n) (0xA000u | ((addr) << 7) | ((n) - 1u))
#define CMD_WREG(addr, n) (0x6000u | ((addr) << 7) | ((n) - 1u))
#define REG_ID 0x00u
#define REG_CLOCK 0x03u
#define ID_CHANNELS_4 0x24u       /* ID[15:8] of the four-channel part */
#define CLOCK_ALL_CHANNELS 0x0F00u
#define CLOCK_PWR_HIGH_RESOLUTION 0x0002u
#define RESET_LOW_US 1000u        /* > 2048 CLKIN periods at 2.05 MHz and above */
#define RESET_RECOVERY_US 1000u

const uint16_t k_ads_osr[ADS_OSR_CODES] = {128, 256, 512, 1024, 2048, 4096, 8192, 16256};

/* CRC-16-CCITT, four bits at a time. */
static uint16_t crc16(const uint8_t *p, unsigned n)
{
    static const uint16_t k_nibble[16] = {0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
                                          0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF};
    uint16_t crc = 0xFFFFu;
    for (unsigned i = 0; i < n; i++) {
        crc = (uint16_t)((crc << 4) ^ k_nibble[(crc >> 12) ^ (p[i] >> 4)]);
        crc = (uint16_t)((crc << 4) ^ k_nibble[(crc >> 12) ^ (p[i] & 0x0Fu)]);
    }
    return crc;
}

/* One frame with up to two command words; returns the first response word. */
static uint16_t frame(uint16_t w0, uint16_t w1)
{
    uint8_t tx[ADS_FRAME_BYTES] = {(uint8_t)(w0 >> 8), (uint8_t)w0, 0, (uint8_t)(w1 >> 8), (uint8_t)w1};
    uint8_t rx[ADS_FRAME_BYTES];
    spi_frame(tx, rx, ADS_FRAME_BYTES);
    return (uint16_t)((rx[0] << 8) | rx[1]);
}

/* Hardware reset through SYNC/RESET, then reads ID to see whether the ADC is there. */
bool ads_init(void)
{
    gpio_output(BOARD_ADC_SYNC_PORT, BOARD_ADC_SYNC_PIN, false);
    timer_us_delay(RESET_LOW_US);
    gpio_write(BOARD_ADC_SYNC_PORT, BOARD_ADC_SYNC_PIN, true);
    timer_us_delay(RESET_RECOVERY_US);
    frame(CMD_RREG(REG_ID, 1u), 0);
    uint16_t id = frame(CMD_NULL, 0);
    return (id >> 8) == ID_CHANNELS_4;
}

/* Writes CLOCK: all channels on, high-resolution mode, the given oversampling ratio. */
void ads_set_osr(unsigned code)
{
    frame(CMD_WREG(REG_CLOCK, 1u), (uint16_t)(CLOCK_ALL_CHANNELS | ((code & 7u) << 2) | CLOCK_PWR_HIGH_RESOLUTION));
    frame(CMD_NULL, 0); /* carries the write's acknowledgement */
}

/* Reads one data frame into four sign-extended channel values and checks its CRC. */
bool ads_read(int32_t ch[4])
{
    uint8_t rx[ADS_FRAME_BYTES];
    spi_frame(0, rx, ADS_FRAME_BYTES);
    for (unsigned c = 0; c < 4; c++) {
        const uint8_t *w = &rx[3u * (c + 1u)];
        uint32_t u = ((uint32_t)w[0] << 24) | ((uint32_t)w[1] << 16) | ((uint32_t)w[2] << 8);
        ch[c] = (int32_t)u >> 8; /* sign-extend 24 to 32 bits */
    }
    uint16_t crc = (uint16_t)((rx[15] << 8) | rx[16]);
    return crc16(rx, 15u) == crc;
}
