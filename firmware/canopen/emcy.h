/* emcy.h -- emergency producer with error register (0x1001) and history (0x1003).
 *
 * An error is raised once when its condition appears and cleared when it goes; the
 * error register is the union of the classes of the active errors, and when the last
 * one clears an "error reset" EMCY (code 0x0000) is sent. */
#ifndef EMCY_H
#define EMCY_H

#include <stdint.h>

/* The error codes (EMCY_*), generated from protocol/emcy.toml, which the host's table
 * and docs/protocol.md come from too. */
#include "emcy_gen.h"

void emcy_init(uint8_t node_id);
/* Raises error `code` (no-op while it is already active); info: 5 manufacturer bytes. */
void emcy_raise(uint16_t code, const uint8_t info[5]);
/* Sends a one-off EMCY for an event that has no lasting condition (e.g. lost samples). */
void emcy_event(uint16_t code, const uint8_t info[5]);
void emcy_clear(uint16_t code);
int emcy_active(uint16_t code);
/* Sends queued EMCY frames once their inhibit time (0x1015) allows. */
void emcy_process(uint32_t dt_us);

#endif
