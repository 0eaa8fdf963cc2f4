/* test_vectors.c -- replays the files in protocol/vectors (frames in, frames out) against
 * the firmware core through the test HAL.  The same files are replayed against the
 * SIL build by tests/protocol/test_vectors.py. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "acq.h"
#include "app.h"
#include "minitest.h"
#include "sample_fifo.h"
#include "test_hal.h"

#define NODE 0x10
#define MAX_ITEMS 512

typedef enum { IT_RESET, IT_TX, IT_RX, IT_WAIT, IT_SAMPLE } item_kind_t;

typedef struct {
    item_kind_t kind;
    int line;
    can_frame_t frame;  /* IT_TX (to the device) and IT_RX (expected from it) */
    uint32_t wait_ms;
    sample_t sample;
} item_t;

static int parse_frame(char *p, can_frame_t *f)
{
    char *end;
    unsigned long id = strtoul(p, &end, 16);
    if (end == p || id > 0x7FF)
        return 0;
    f->id = (uint16_t)id;
    f->dlc = 0;
    p = end;
    for (;;) {
        unsigned long b = strtoul(p, &end, 16);
        if (end == p)
            break;
        if (f->dlc >= 8 || b > 0xFF)
            return 0;
        f->data[f->dlc++] = (uint8_t)b;
        p = end;
    }
    return 1;
}

static int parse_sample(char *p, sample_t *s)
{
    memset(s, 0, sizeof *s);
    unsigned gain = 0, flags = 0;
    for (char *tok = strtok(p, " \t\r\n"); tok; tok = strtok(NULL, " \t\r\n")) {
        char *eq = strchr(tok, '=');
        if (!eq)
            return 0;
        *eq = 0;
        long long v = strtoll(eq + 1, NULL, 0);
        if (!strcmp(tok, "seq"))
            s->seq = (uint8_t)v;
        else if (!strcmp(tok, "time"))
            s->t_us = (uint32_t)v;
        else if (!strcmp(tok, "det"))
            s->det = (int32_t)v;
        else if (!strcmp(tok, "gain"))
            gain = (unsigned)v;
        else if (!strcmp(tok, "flags"))
            flags = (unsigned)v;
        else if (!strcmp(tok, "ref"))
            s->ref = (int32_t)v;
        else if (!strcmp(tok, "pos"))
            s->pos[3] = (int32_t)v; /* the stream carries the position axis, 4 by default */
        else
            return 0;
    }
    s->gain_flags = (uint8_t)(gain | flags);
    return 1;
}

static int load(const char *path, item_t *items)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        printf("  cannot open %s (run the tests from the repository root)\n", path);
        return -1;
    }
    char buf[256];
    int n = 0, line = 0;
    while (fgets(buf, sizeof buf, fp)) {
        line++;
        char *h = strchr(buf, '#');
        if (h)
            *h = 0;
        char *p = buf;
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p || *p == '\n' || *p == '\r')
            continue;
        item_t *it = &items[n];
        it->line = line;
        int ok = 1;
        if (!strncmp(p, "reset", 5))
            it->kind = IT_RESET;
        else if (*p == '>') {
            it->kind = IT_TX;
            ok = parse_frame(p + 1, &it->frame);
        } else if (*p == '<') {
            it->kind = IT_RX;
            ok = parse_frame(p + 1, &it->frame);
        } else if (!strncmp(p, "wait", 4)) {
            it->kind = IT_WAIT;
            it->wait_ms = (uint32_t)strtoul(p + 4, NULL, 10);
        } else if (!strncmp(p, "sample", 6)) {
            it->kind = IT_SAMPLE;
            ok = parse_sample(p + 6, &it->sample);
        } else
            ok = 0;
        if (!ok) {
            printf("  %s:%d: cannot parse: %s", path, line, buf);
            fclose(fp);
            return -1;
        }
        if (++n >= MAX_ITEMS)
            break;
    }
    fclose(fp);
    return n;
}

static int by_id(const void *a, const void *b)
{
    return (int)((const can_frame_t *)a)->id - (int)((const can_frame_t *)b)->id;
}

static void print_frame(const char *tag, const can_frame_t *f)
{
    printf("      %s %03X", tag, f->id);
    for (unsigned i = 0; i < f->dlc; i++)
        printf(" %02X", f->data[i]);
    printf("\n");
}

/* Compares what the device produced with the expected frames (both in identifier order). */
static void compare(const char *path, int line, can_frame_t *got, unsigned n_got, can_frame_t *want, unsigned n_want)
{
    qsort(got, n_got, sizeof *got, by_id);
    qsort(want, n_want, sizeof *want, by_id);
    int same = n_got == n_want;
    for (unsigned i = 0; same && i < n_got; i++)
        same = got[i].id == want[i].id && got[i].dlc == want[i].dlc && !memcmp(got[i].data, want[i].data, got[i].dlc);
    CHECK(same, "%s:%d: the device's frames differ from the vector", path, line);
    if (!same) {
        for (unsigned i = 0; i < n_want; i++)
            print_frame("want", &want[i]);
        for (unsigned i = 0; i < n_got; i++)
            print_frame("got ", &got[i]);
    }
}

static void replay(const char *path)
{
    static item_t items[MAX_ITEMS];
    int n = load(path, items);
    CHECK(n > 0, "%s has no items", path);
    if (n <= 0)
        return;
    static can_frame_t got[TH_FRAMES_MAX], want[64];
    for (int i = 0; i < n;) {
        item_t *it = &items[i];
        unsigned n_got = 0;
        switch (it->kind) {
        case IT_RESET: th_power_on(NODE); break;
        case IT_TX: th_rx(&it->frame); break;
        case IT_WAIT: th_wait_ms(it->wait_ms); break;
        case IT_SAMPLE: n_got = acq_encode(&it->sample, got, 4); break;
        case IT_RX:
            CHECK(0, "%s:%d: an expected frame with no action before it", path, it->line);
            i++;
            continue;
        }
        if (it->kind != IT_SAMPLE)
            n_got = th_take(got, TH_FRAMES_MAX);
        unsigned n_want = 0;
        int j = i + 1;
        while (j < n && items[j].kind == IT_RX && n_want < 64)
            want[n_want++] = items[j++].frame;
        compare(path, it->line, got, n_got, want, n_want);
        i = j;
    }
}

static void test_vectors_sdo_server(void) { replay("protocol/vectors/sdo_server.txt"); }
static void test_vectors_nmt_heartbeat(void) { replay("protocol/vectors/nmt_heartbeat.txt"); }
static void test_vectors_sample_stream(void) { replay("protocol/vectors/sample_stream.txt"); }

void run_vector_tests(void);
void run_vector_tests(void)
{
    mt_run("vectors: sdo_server.txt", test_vectors_sdo_server);
    mt_run("vectors: nmt_heartbeat.txt", test_vectors_nmt_heartbeat);
    mt_run("vectors: sample_stream.txt", test_vectors_sample_stream);
}
