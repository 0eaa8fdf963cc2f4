/* pdo.h -- process data objects with configurable mapping (CiA 301).
 *
 * TPDOs that map an entry of the Sample record (0x2110) or of the latched positions
 * (0x2111) form the sample stream: the acquisition asks for them once per sample.
 * Every other TPDO with transmission type 254/255 is sent when one of its mapped
 * values changes (subject to its inhibit time), periodically if its event timer is
 * set, and once on entering OPERATIONAL.  RPDOs write their mapped objects through
 * the dictionary's checks and hooks.  Only transmission types 254 and 255 exist:
 * the device has no SYNC consumer. */
#ifndef PDO_H
#define PDO_H

#include <stdbool.h>
#include <stdint.h>

#include "can_frame.h"

#define PDO_COUNT 4u

void pdo_init(uint8_t node_id);
/* Called when the node enters OPERATIONAL: change-driven TPDOs go out once. */
void pdo_on_operational(void);
void pdo_process(uint32_t dt_us);
/* Handles a frame if it is an enabled RPDO; true if it was one. */
bool pdo_on_frame(const can_frame_t *f);
/* Number of enabled stream TPDOs and packing of the k-th of them from the present values. */
unsigned pdo_stream_count(void);
bool pdo_pack_stream(unsigned k, can_frame_t *out);

#endif
