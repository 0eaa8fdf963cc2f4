/* sil_bus.h -- the virtual CAN bus of the SIL board (internal to port/sil). */
#ifndef SIL_BUS_H
#define SIL_BUS_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"
#include "sil_api.h"

void bus_reset(void);
/* Device controller side (hal.h). */
bool bus_device_send(const can_frame_t *f, uint64_t now);
void bus_device_recover(uint64_t now);
/* Host side. */
int bus_host_send(const sil_frame_t *f, uint64_t now);
int bus_host_take(sil_frame_t *out, int max);
int bus_host_pending(void);
/* Event loop. */
uint64_t bus_next_event(void);
void bus_process(uint64_t now);
bool bus_busy(void);
void bus_stats(sil_bus_stats_t *out);
void bus_fault(int kind, uint32_t count, uint64_t now);
uint32_t bus_frame_bits(uint32_t id, uint32_t dlc, const uint8_t *data);

#endif
