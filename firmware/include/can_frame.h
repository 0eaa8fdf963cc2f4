/* A classic CAN data frame (11-bit identifier, up to 8 bytes): the unit every
 * layer of the firmware and every port exchanges. */
#ifndef CAN_FRAME_H
#define CAN_FRAME_H

#include <stdint.h>

typedef struct {
    uint16_t id;      /* 11-bit identifier */
    uint8_t dlc;      /* 0..8 */
    uint8_t data[8];
} can_frame_t;

#endif
