/* sample_fifo.h -- single-producer single-consumer ring between the conversion
 * interrupt (producer) and the CAN transmit path (consumer).  The producer never
 * waits: when the ring is full the sample is dropped and counted. */
#ifndef SAMPLE_FIFO_H
#define SAMPLE_FIFO_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "od_gen.h"

/* 0x2000:04 Sample FIFO capacity in the EDS (gen_od.py checks it is a power of two) */
#define SAMPLE_FIFO_LEN OD_SAMPLE_FIFO_CAPACITY

typedef struct {
    uint32_t t_us;
    int32_t det, ref;
    int32_t pos[4];
    uint8_t seq;
    uint8_t gain_flags;
} sample_t;

typedef struct {
    sample_t buf[SAMPLE_FIFO_LEN];
    atomic_uint head; /* written by the producer */
    atomic_uint tail; /* written by the consumer */
    uint32_t dropped;
    uint16_t high_water;
} sample_fifo_t;

void sample_fifo_init(sample_fifo_t *f);
/* Producer side (interrupt): false if full (the sample is counted as dropped). */
bool sample_fifo_push(sample_fifo_t *f, const sample_t *s);
/* Consumer side (main loop). */
bool sample_fifo_pop(sample_fifo_t *f, sample_t *out);
unsigned sample_fifo_level(sample_fifo_t *f);

#endif
