/* sample_fifo.c -- lock-free SPSC ring of samples. */
#include "sample_fifo.h"

void sample_fifo_init(sample_fifo_t *f)
{
    atomic_store(&f->head, 0u);
    atomic_store(&f->tail, 0u);
    f->dropped = 0;
    f->high_water = 0;
}

bool sample_fifo_push(sample_fifo_t *f, const sample_t *s)
{
    unsigned head = atomic_load_explicit(&f->head, memory_order_relaxed);
    unsigned tail = atomic_load_explicit(&f->tail, memory_order_acquire);
    unsigned level = head - tail;
    if (level >= SAMPLE_FIFO_LEN) {
        f->dropped++;
        return false;
    }
    f->buf[head % SAMPLE_FIFO_LEN] = *s;
    atomic_store_explicit(&f->head, head + 1u, memory_order_release);
    if (level + 1u > f->high_water)
        f->high_water = (uint16_t)(level + 1u);
    return true;
}

bool sample_fifo_pop(sample_fifo_t *f, sample_t *out)
{
    unsigned tail = atomic_load_explicit(&f->tail, memory_order_relaxed);
    unsigned head = atomic_load_explicit(&f->head, memory_order_acquire);
    if (head == tail)
        return false;
    *out = f->buf[tail % SAMPLE_FIFO_LEN];
    atomic_store_explicit(&f->tail, tail + 1u, memory_order_release);
    return true;
}

unsigned sample_fifo_level(sample_fifo_t *f)
{
    return atomic_load(&f->head) - atomic_load(&f->tail);
}
