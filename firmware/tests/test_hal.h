/* test_hal.h -- a hal.h for unit tests: records the firmware's outputs and lets a
 * test drive time, switches, conversions and CAN reception. */
#ifndef TEST_HAL_H
#define TEST_HAL_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"

#define TH_FRAMES_MAX 4096

typedef struct {
    uint32_t time_us;
    bool step_timer_on;
    uint32_t step_hz;
    int32_t steps[4];          /* net step pulses per axis (what the motor did) */
    uint32_t pulses[4];        /* all pulses */
    bool enabled[4];
    int32_t switch_lo[4][3], switch_hi[4][3]; /* switch k of axis n active while lo <= steps <= hi */
    bool adc_on;
    uint32_t adc_period_us;
    uint8_t gain;
    bool shutter;
    bool interlock, lamp;
    can_frame_t frames[TH_FRAMES_MAX];
    unsigned n_frames;
    bool can_refuse;           /* no free mailbox: the firmware must queue */
    uint32_t next_conversion_us;
    /* detector value of a conversion at time t with the motors at steps[] (NULL: 1e6 counts) */
    int32_t (*detector)(uint32_t t_us, const int32_t steps[4], uint8_t gain);
    unsigned conversions;
} test_hal_t;

extern test_hal_t th;

/* Resets the recorded state (switches inactive, interlock closed, lamp ready). */
void th_reset(void);
/* Powers the device on: th_reset() and app_init(node). */
void th_power_on(uint8_t node_id);
/* Passes ms milliseconds: the main loop each 1 ms, step ticks at their rate while on. */
void th_wait_ms(uint32_t ms);
/* Passes one step tick (20 us at 50 kHz) and a main-loop pass every 5 ticks. */
void th_tick(void);
/* Delivers a frame to the firmware and runs the main loop once. */
void th_rx(const can_frame_t *f);
/* Takes the frames the firmware sent since the last call. */
unsigned th_take(can_frame_t *out, unsigned max);
/* Convenience: expedited SDO write/read through the real SDO server; 0 or abort code. */
uint32_t th_sdo_write(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, unsigned size);
uint32_t th_sdo_read(uint8_t node, uint16_t index, uint8_t sub, uint32_t *value);
void th_set_switch(int axis, int kind, int32_t lo, int32_t hi);

#endif
