/* acq.h -- time-stamped acquisition: each conversion becomes a sample with its
 * sequence number, device time, detector and reference counts, the gain stage it
 * was converted at, flags, and the positions of all axes latched at that instant.
 *
 * Free-running acquisition keeps every sample; a sweep's window keeps the samples
 * whose swept-axis position lies between the window's ends.  Samples wait in a FIFO
 * for CAN; the interrupt never waits for the FIFO. */
#ifndef ACQ_H
#define ACQ_H

#include <stdbool.h>
#include <stdint.h>

#include "axis402.h"
#include "can_frame.h"

void acq_init(axis_t axes[]);
/* Starts free-running acquisition (0x2100:02 = 1). */
uint32_t acq_start_free(void);
/* Starts conversions for a sweep: samples count while axis `n` is within [from, to]. */
void acq_start_window(uint8_t n, int32_t from, int32_t to);
void acq_stop(void);
bool acq_running(void);
bool acq_window_entered(void);
bool acq_window_passed(void);
uint32_t acq_window_samples(void);
/* Samples not yet handed to CAN. */
unsigned acq_pending(void);
/* A sweep holds the acquisition from the start of its run-up to the end of its run-out:
 * while it is held, the rate (0x2100:01), the control (0x2100:02) and the position
 * axis (0x2100:07) refuse writes, although the ADC is idle in the run-up and run-out. */
void acq_claim(void);
void acq_release(void);

/* Conversion interrupt (data-ready): t_us is the captured device time. */
void acq_on_conversion(uint32_t t_us, int32_t det, int32_t ref);
/* The sample-stream source of can_tx: the next frame of the oldest sample. */
bool acq_next_frame(can_frame_t *out);
void acq_poll(uint32_t dt_us);
/* Builds a sample's stream frames (tests and test vectors use this directly). */
unsigned acq_encode(const void *sample, can_frame_t out[], unsigned max);

#endif
