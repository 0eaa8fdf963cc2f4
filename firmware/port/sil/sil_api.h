/* sil_api.h -- what the simulator (sim/gonio_sim, through ctypes) sees of the SIL
 * build: a virtual board in virtual time, running the unchanged firmware core.
 *
 * The board has a microsecond clock that advances only inside sil_run_until(); the
 * step timer, the ADC data-ready, the CAN bus and the main loop are events on it.
 * The CAN bus is modelled bit-accurately at 1 Mbit/s (stuffing, arbitration by
 * identifier, intermission) with two nodes: the firmware's controller (three
 * mailboxes) and the host side, which python-can reaches through sil_host_*. */
#ifndef SIL_API_H
#define SIL_API_H

#include <stdint.h>

#define SIL_API __attribute__((visibility("default")))
#define SIL_ABI_VERSION 2

typedef struct {
    uint64_t t_us;   /* end of frame on the bus (virtual time) */
    uint32_t id;
    uint8_t dlc;
    uint8_t data[8];
    uint8_t pad[3];
} sil_frame_t;

/* Per-conversion callback: the plant returns both ADC channels (24-bit counts)
 * for the physical motor positions, gain stage and shutter state at time t_us. */
typedef void (*sil_adc_fn)(uint64_t t_us, const int32_t *phys_steps, uint32_t gain_stage, uint32_t shutter_open,
                           int32_t *det, int32_t *ref);

typedef struct {
    uint64_t frames_device, frames_host;  /* frames completed by each node */
    uint64_t bits_device, bits_host;      /* bus time each node used, in bits (= us) */
    uint64_t error_frames;
    uint64_t dropped_to_host, dropped_from_host;
    uint64_t host_queue_max;
    uint32_t tec;                         /* device transmit error counter */
    uint32_t error_state;                 /* 0 active, 1 passive, 2 bus-off */
} sil_bus_stats_t;

typedef struct {
    uint32_t gain_stage;
    uint32_t shutter_open;
    uint32_t step_timer_on;
    uint32_t adc_on;
    uint32_t adc_period_us;
    uint32_t axis_enabled[4];
} sil_outputs_t;

enum { SIL_SW_HOME = 0, SIL_SW_NEG = 1, SIL_SW_POS = 2 };
enum {
    SIL_FAULT_DROP_TO_HOST = 1,   /* the next N device frames never reach the host */
    SIL_FAULT_DROP_FROM_HOST = 2, /* the next N host frames never reach the device */
    SIL_FAULT_ERROR_FRAMES = 3,   /* the next N device transmissions are destroyed (retransmitted) */
    SIL_FAULT_BUS_OFF = 4,        /* the device controller goes bus-off now */
    SIL_FAULT_DELAY_HOST = 5,     /* host frames wait N us before competing for the bus */
};

SIL_API int sil_abi_version(void);
/* Power-on (or reset) of the board; the device clock starts at clock_offset_us. */
SIL_API void sil_power_on(uint32_t node_id, uint32_t clock_offset_us);
SIL_API uint64_t sil_now(void);
/* Processes every event up to and including t_us; afterwards now = t_us.  With
 * stop_at_host_rx, returns 1 right after the first instant at which a frame reached
 * the host (now is then that instant), so the host can answer at the right time. */
SIL_API int sil_run_until(uint64_t t_us, int stop_at_host_rx);
/* What the rig is doing (0: nothing, the clock may stop): SIL_BUSY_* bits. */
#define SIL_BUSY_STEPPING 1
#define SIL_BUSY_CONVERTING 2
#define SIL_BUSY_BUS 4
#define SIL_BUSY_MAIN_LOOP 8
SIL_API int sil_busy(void);
SIL_API int sil_host_send(const sil_frame_t *f);
SIL_API int sil_host_take(sil_frame_t *out, int max);
SIL_API int sil_host_pending(void);
SIL_API void sil_set_adc(sil_adc_fn fn);
SIL_API void sil_set_inputs(int interlock_closed, int lamp_ready);
/* Switch `kind` of `axis` is active while lo <= physical steps <= hi (lo > hi: never). */
SIL_API void sil_set_switch(int axis, int kind, int32_t lo, int32_t hi);
SIL_API int32_t sil_phys_steps(int axis);
SIL_API void sil_set_phys_steps(int axis, int32_t steps);
/* A stalled axis takes step pulses without moving. */
SIL_API void sil_set_stall(int axis, int stalled);
SIL_API void sil_get_outputs(sil_outputs_t *out);
SIL_API void sil_bus_stats(sil_bus_stats_t *out);
SIL_API void sil_bus_fault(int kind, uint32_t count);
SIL_API void sil_set_main_loop_period(uint32_t us);
/* Bits a classic data frame takes on the bus, stuffing and intermission included. */
SIL_API uint32_t sil_frame_bits(uint32_t id, uint32_t dlc, const uint8_t *data);

#endif
