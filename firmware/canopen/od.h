/* od.h -- access to the object dictionary generated from protocol/gonio.eds.
 *
 * The tables (g_od_entries, the g_od storage and the ODE_* identifiers) are
 * generated; this module checks access, length and limits, converts between the
 * little-endian bus representation and the stored values, and lets application
 * modules hook reads and writes of the entries they own. */
#ifndef OD_H
#define OD_H

#include <stdbool.h>
#include <stdint.h>

/* entry attributes */
#define OD_A_R 0x01u       /* readable */
#define OD_A_W 0x02u       /* writable */
#define OD_A_CONST 0x04u   /* value never changes */
#define OD_A_TPDO 0x08u    /* may be mapped into a TPDO */
#define OD_A_RPDO 0x10u    /* may be mapped into an RPDO */
#define OD_A_LIMITS 0x20u  /* low/high are enforced on writes */
#define OD_A_NODEID 0x40u  /* default is relative to the node-ID */

/* CiA 301 data type codes used by the dictionary */
#define OD_T_BOOLEAN 0x01u
#define OD_T_I8 0x02u
#define OD_T_I16 0x03u
#define OD_T_I32 0x04u
#define OD_T_U8 0x05u
#define OD_T_U16 0x06u
#define OD_T_U32 0x07u
#define OD_T_REAL32 0x08u
#define OD_T_VISIBLE_STRING 0x09u
#define OD_T_OCTET_STRING 0x0Au
#define OD_T_DOMAIN 0x0Fu
#define OD_T_I24 0x10u
#define OD_T_U24 0x16u

/* SDO abort codes (CiA 301) */
#define SDO_ABORT_TOGGLE 0x05030000u
#define SDO_ABORT_TIMEOUT 0x05040000u
#define SDO_ABORT_COMMAND 0x05040001u
#define SDO_ABORT_BLOCK_SIZE 0x05040002u
#define SDO_ABORT_BLOCK_SEQUENCE 0x05040003u
#define SDO_ABORT_CRC 0x05040004u
#define SDO_ABORT_UNSUPPORTED 0x06010000u
#define SDO_ABORT_WRITE_ONLY 0x06010001u
#define SDO_ABORT_READ_ONLY 0x06010002u
#define SDO_ABORT_NO_OBJECT 0x06020000u
#define SDO_ABORT_NOT_MAPPABLE 0x06040041u
#define SDO_ABORT_PDO_LENGTH 0x06040042u
#define SDO_ABORT_TYPE_MISMATCH 0x06070010u
#define SDO_ABORT_TOO_LONG 0x06070012u
#define SDO_ABORT_TOO_SHORT 0x06070013u
#define SDO_ABORT_NO_SUBINDEX 0x06090011u
#define SDO_ABORT_INVALID_VALUE 0x06090030u
#define SDO_ABORT_VALUE_HIGH 0x06090031u
#define SDO_ABORT_VALUE_LOW 0x06090032u
#define SDO_ABORT_GENERAL 0x08000000u
#define SDO_ABORT_STATE 0x08000022u

typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t type;
    uint8_t attr;
    uint16_t size;   /* bytes on the bus (strings: length) */
    void *data;      /* storage in g_od, or constant bytes */
    int32_t def;     /* default (REAL32: bit pattern) */
    int32_t low, high;
} od_entry_t;

#include "od_gen.h"

extern od_data_t g_od;
extern const od_entry_t g_od_entries[OD_ENTRY_COUNT];
extern const uint8_t g_od_digest[32];
extern const uint8_t g_od_eds_blob[OD_EDS_BLOB_LEN];

/* Hooks of one entry.  on_write sees the decoded new value before it is stored and
 * returns 0 to accept or an SDO abort code; on_read refreshes the stored value. */
typedef uint32_t (*od_write_hook_t)(uint16_t id, int64_t value);
typedef void (*od_read_hook_t)(uint16_t id);
typedef struct {
    od_read_hook_t on_read;
    od_write_hook_t on_write;
} od_hook_t;

/* The bytes of a value being read: numbers are encoded into buf, strings point. */
typedef struct {
    const uint8_t *ptr;
    uint32_t len;
    uint8_t buf[4];
} od_view_t;

/* Finds an entry; returns 0 and its id, or SDO_ABORT_NO_OBJECT / _NO_SUBINDEX. */
uint32_t od_find(uint16_t index, uint8_t subindex, uint16_t *id);
/* Reads with access check and read hook (the SDO server's and TPDOs' path). */
uint32_t od_read(uint16_t id, od_view_t *out);
/* Writes bus bytes with access, length, limit and hook checks (SDO and RPDO path). */
uint32_t od_write(uint16_t id, const uint8_t *src, uint32_t len);
/* Internal typed access without checks, for the modules that own the values. */
int64_t od_get(uint16_t id);
void od_set(uint16_t id, int64_t value);
/* Loads the EDS defaults of every entry with first <= index <= last. */
void od_load_defaults(uint16_t first, uint16_t last, uint8_t node_id);
void od_set_hook(uint16_t id, const od_hook_t *hook);
void od_clear_hooks(void);

static inline const od_entry_t *od_entry(uint16_t id) { return &g_od_entries[id]; }

#endif
