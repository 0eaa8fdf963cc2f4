/* fuzz_dispatch.c -- libFuzzer target over the frame dispatcher, the SDO server and
 * everything they reach (NMT, PDO mapping hooks, axis control, sweeps), with the
 * address and undefined-behaviour sanitizers.
 *
 * Input: a sequence of records.  Each starts with an opcode byte:
 *   0x00..0xEF  a CAN frame: next two bytes the identifier (the opcode's low nibble
 *               picks frequent ones: 0 raw id, 1 SDO request, 2 NMT, 3 RPDO 1..4 ...),
 *               one byte DLC, then that many data bytes
 *   0xF0..0xFF  pass (opcode & 0x0F) + 1 milliseconds, with step ticks and conversions */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "test_hal.h"

#define NODE 0x10

static int32_t fuzz_detector(uint32_t t, const int32_t steps[4], uint8_t gain)
{
    return (int32_t)((t * 2654435761u) ^ (uint32_t)steps[3] ^ gain) >> 8;
}

static uint16_t pick_id(uint8_t op, uint16_t raw)
{
    switch (op & 0x0F) {
    case 1: return 0x600 + NODE;
    case 2: return 0x000;
    case 3: return (uint16_t)(0x200 + 0x100 * (raw & 3) + NODE);
    case 4: return 0x701;
    default: return raw & 0x7FF;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    th_power_on(NODE);
    th.detector = fuzz_detector;
    size_t i = 0;
    while (i < size) {
        uint8_t op = data[i++];
        if (op >= 0xF0) {
            th_wait_ms((op & 0x0Fu) + 1u);
        } else {
            if (i + 3 > size)
                break;
            can_frame_t f;
            f.id = pick_id(op, (uint16_t)(data[i] | data[i + 1] << 8));
            f.dlc = data[i + 2] > 8 ? 8 : data[i + 2];
            i += 3;
            memset(f.data, 0, sizeof f.data);
            size_t n = f.dlc < size - i ? f.dlc : size - i;
            memcpy(f.data, data + i, n);
            i += n;
            th_rx(&f);
        }
        th.n_frames = 0;
    }
    return 0;
}
