/* od.c -- checked access to the generated object dictionary. */
#include "od.h"

#include <string.h>

static const od_hook_t *s_hooks[OD_ENTRY_COUNT];

/* First entry whose (index, sub-index) is not below the key. */
static int lower_bound(uint32_t key)
{
    int lo = 0, hi = (int)OD_ENTRY_COUNT;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        uint32_t k = ((uint32_t)g_od_entries[mid].index << 8) | g_od_entries[mid].subindex;
        if (k < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Binary search of the (index, sub-index)-sorted entry table. */
uint32_t od_find(uint16_t index, uint8_t subindex, uint16_t *id)
{
    int i = lower_bound(((uint32_t)index << 8) | subindex);
    if (i < (int)OD_ENTRY_COUNT && g_od_entries[i].index == index && g_od_entries[i].subindex == subindex) {
        *id = (uint16_t)i;
        return 0;
    }
    int first = lower_bound((uint32_t)index << 8);
    bool index_exists = first < (int)OD_ENTRY_COUNT && g_od_entries[first].index == index;
    return index_exists ? SDO_ABORT_NO_SUBINDEX : SDO_ABORT_NO_OBJECT;
}

static bool is_signed(uint8_t type)
{
    return type == OD_T_I8 || type == OD_T_I16 || type == OD_T_I32 || type == OD_T_I24;
}

/* Typed read of the stored value. */
int64_t od_get(uint16_t id)
{
    const od_entry_t *e = &g_od_entries[id];
    switch (e->type) {
    case OD_T_BOOLEAN:
    case OD_T_U8: return *(const uint8_t *)e->data;
    case OD_T_I8: return *(const int8_t *)e->data;
    case OD_T_U16: return *(const uint16_t *)e->data;
    case OD_T_I16: return *(const int16_t *)e->data;
    case OD_T_U32:
    case OD_T_U24: return *(const uint32_t *)e->data;
    case OD_T_I32:
    case OD_T_I24: return *(const int32_t *)e->data;
    case OD_T_REAL32: {
        int32_t bits;
        memcpy(&bits, e->data, 4);
        return bits;
    }
    default: return 0;
    }
}

/* Typed store (REAL32 takes the bit pattern). */
void od_set(uint16_t id, int64_t v)
{
    const od_entry_t *e = &g_od_entries[id];
    switch (e->type) {
    case OD_T_BOOLEAN:
    case OD_T_U8: *(uint8_t *)e->data = (uint8_t)v; break;
    case OD_T_I8: *(int8_t *)e->data = (int8_t)v; break;
    case OD_T_U16: *(uint16_t *)e->data = (uint16_t)v; break;
    case OD_T_I16: *(int16_t *)e->data = (int16_t)v; break;
    case OD_T_U32: *(uint32_t *)e->data = (uint32_t)v; break;
    case OD_T_U24: *(uint32_t *)e->data = (uint32_t)v & 0xFFFFFFu; break;
    case OD_T_I32: *(int32_t *)e->data = (int32_t)v; break;
    case OD_T_I24: {
        int32_t x = (int32_t)((uint32_t)v << 8) >> 8; /* keep the value's low 24 bits, signed */
        *(int32_t *)e->data = x;
        break;
    }
    case OD_T_REAL32: {
        int32_t bits = (int32_t)v;
        memcpy(e->data, &bits, 4);
        break;
    }
    default: break;
    }
}

uint32_t od_read(uint16_t id, od_view_t *out)
{
    const od_entry_t *e = &g_od_entries[id];
    if (!(e->attr & OD_A_R))
        return SDO_ABORT_WRITE_ONLY;
    if (s_hooks[id] && s_hooks[id]->on_read)
        s_hooks[id]->on_read(id);
    if (e->type == OD_T_VISIBLE_STRING || e->type == OD_T_OCTET_STRING || e->type == OD_T_DOMAIN) {
        out->ptr = (const uint8_t *)e->data;
        out->len = e->size;
        return 0;
    }
    uint32_t u = (uint32_t)od_get(id);
    for (unsigned i = 0; i < e->size; i++)
        out->buf[i] = (uint8_t)(u >> (8 * i));
    out->ptr = out->buf;
    out->len = e->size;
    return 0;
}

uint32_t od_write(uint16_t id, const uint8_t *src, uint32_t len)
{
    const od_entry_t *e = &g_od_entries[id];
    if (!(e->attr & OD_A_W) || (e->attr & OD_A_CONST))
        return SDO_ABORT_READ_ONLY;
    if (e->type == OD_T_VISIBLE_STRING || e->type == OD_T_OCTET_STRING || e->type == OD_T_DOMAIN)
        return SDO_ABORT_UNSUPPORTED; /* the dictionary has no writable byte strings */
    if (len > e->size)
        return SDO_ABORT_TOO_LONG;
    if (len < e->size)
        return SDO_ABORT_TOO_SHORT;
    uint32_t u = 0;
    for (unsigned i = 0; i < len; i++)
        u |= (uint32_t)src[i] << (8 * i);
    int64_t v;
    if (is_signed(e->type)) {
        unsigned bits = 8u * e->size;
        v = (int64_t)(int32_t)(u << (32 - bits)) >> (32 - bits);
    } else {
        v = u;
    }
    if (e->type == OD_T_BOOLEAN && v > 1)
        return SDO_ABORT_INVALID_VALUE;
    if ((e->attr & OD_A_LIMITS) && e->type != OD_T_REAL32) {
        if (v < e->low)
            return SDO_ABORT_VALUE_LOW;
        if (v > e->high)
            return SDO_ABORT_VALUE_HIGH;
    }
    if (s_hooks[id] && s_hooks[id]->on_write) {
        uint32_t abort = s_hooks[id]->on_write(id, v);
        if (abort)
            return abort;
    }
    od_set(id, v);
    return 0;
}

void od_load_defaults(uint16_t first, uint16_t last, uint8_t node_id)
{
    for (uint16_t i = 0; i < OD_ENTRY_COUNT; i++) {
        const od_entry_t *e = &g_od_entries[i];
        if (e->index < first || e->index > last)
            continue;
        if (e->type == OD_T_VISIBLE_STRING || e->type == OD_T_OCTET_STRING || e->type == OD_T_DOMAIN)
            continue;
        int64_t v = (e->type == OD_T_U32 || e->type == OD_T_U24) ? (int64_t)(uint32_t)e->def : e->def;
        if (e->attr & OD_A_NODEID)
            v += node_id;
        od_set(i, v);
    }
}

void od_set_hook(uint16_t id, const od_hook_t *hook) { s_hooks[id] = hook; }

void od_clear_hooks(void) { memset(s_hooks, 0, sizeof s_hooks); }
