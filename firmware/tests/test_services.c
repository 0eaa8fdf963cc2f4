/* test_services.c -- PDO mapping rules, EMCY, FIFO overflow, interlock, resets. */
#include <string.h>

#include "app.h"
#include "minitest.h"
#include "test_hal.h"

#define NODE 0x10

static int count_frames(uint16_t id)
{
    int n = 0;
    for (unsigned i = 0; i < th.n_frames; i++)
        n += th.frames[i].id == id;
    return n;
}

static const can_frame_t *last_frame(uint16_t id)
{
    for (unsigned i = th.n_frames; i > 0; i--)
        if (th.frames[i - 1].id == id)
            return &th.frames[i - 1];
    return 0;
}

static void start_node(void)
{
    can_frame_t f = {.id = 0, .dlc = 2, .data = {0x01, NODE}};
    th_rx(&f);
}

static void test_pdo_mapping_follows_the_cia301_procedure(void)
{
    th_power_on(NODE);
    /* TPDO 1 is valid: its mapping may not change */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 0, 0, 1), 0x06010000u);
    CHECK_EQ(th_sdo_write(NODE, 0x1800, 1, 0x80000190u, 4), 0);   /* invalidate */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 1, 0x60410010u, 4), 0x06010000u); /* sub 0 is still 3 */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 0, 0, 1), 0);
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 1, 0x10000020u, 4), 0x06040041u); /* device type: not mappable */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 1, 0x60410008u, 4), 0x06040041u); /* half an object */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 1, 0x60410010u, 4), 0);   /* statusword */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 2, 0x60640020u, 4), 0);   /* position actual */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 3, 0x68640020u, 4), 0);   /* position actual axis 2 */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 0, 3, 1), 0x06040042u);   /* 80 bits do not fit */
    CHECK_EQ(th_sdo_write(NODE, 0x1A00, 0, 2, 1), 0);
    CHECK_EQ(th_sdo_write(NODE, 0x1800, 2, 1, 1), 0x06090030u);   /* SYNC types: no SYNC here */
    CHECK_EQ(th_sdo_write(NODE, 0x1800, 1, 0x20000190u, 4), 0x06090030u); /* 29-bit */
    CHECK_EQ(th_sdo_write(NODE, 0x1800, 1, 0x00000190u, 4), 0);   /* valid again */
    th.n_frames = 0;
    start_node();
    const can_frame_t *f = last_frame(0x190);
    CHECK(f != 0, "remapped TPDO 1 not sent on entering OPERATIONAL");
    if (f) {
        CHECK_EQ(f->dlc, 6);
        CHECK_EQ(f->data[0] | f->data[1] << 8, 0x0640); /* statusword of axis 1 */
    }
}

static void test_statusword_tpdo_sends_on_change_when_enabled(void)
{
    th_power_on(NODE);
    CHECK_EQ(th_sdo_write(NODE, 0x1802, 1, 0x00000390u, 4), 0);
    start_node();
    CHECK_EQ(count_frames(0x390), 1);
    th.n_frames = 0;
    CHECK_EQ(th_sdo_write(NODE, 0x6040, 0, 0x06, 2), 0);
    th_wait_ms(2);
    const can_frame_t *f = last_frame(0x390);
    CHECK(f != 0, "no TPDO 3 after a state change");
    if (f)
        CHECK_EQ(f->data[0] | f->data[1] << 8, 0x0631);
    th.n_frames = 0;
    th_wait_ms(50);
    CHECK_EQ(count_frames(0x390), 0); /* nothing changed, nothing sent */
}

static void test_fifo_overflow_is_counted_flagged_and_reported(void)
{
    th_power_on(NODE);
    start_node();
    CHECK_EQ(th_sdo_write(NODE, 0x2100, 2, 1, 1), 0); /* free-running acquisition */
    th.can_refuse = true;                              /* the bus carries nothing */
    th_wait_ms(200);                                   /* 400 conversions > 128 FIFO places */
    th.can_refuse = false;
    th_wait_ms(1);
    uint32_t lost = 0;
    CHECK_EQ(th_sdo_read(NODE, 0x2100, 5, &lost), 0);
    CHECK(lost > 200, "only %u samples counted lost", lost);
    th_wait_ms(200);
    int flagged = 0, emcy = 0;
    for (unsigned i = 0; i < th.n_frames; i++) {
        if (th.frames[i].id == 0x290 && (th.frames[i].data[1] & 0x40))
            flagged++;
        if (th.frames[i].id == 0x090 && th.frames[i].data[0] == 0x30 && th.frames[i].data[1] == 0xFF)
            emcy++;
    }
    CHECK(flagged >= 1, "no sample carries the samples-lost flag");
    CHECK(emcy >= 1, "no EMCY 0xFF30");
}

static void test_interlock_closes_shutter_and_blocks_opening(void)
{
    th_power_on(NODE);
    start_node();
    CHECK_EQ(th_sdo_write(NODE, 0x2130, 1, 1, 1), 0);
    CHECK(th.shutter, "shutter not open");
    th.n_frames = 0;
    th.interlock = false;
    th_wait_ms(2);
    CHECK(!th.shutter, "shutter still open with the interlock open");
    const can_frame_t *f = last_frame(0x090);
    CHECK(f && f->data[0] == 0x00 && f->data[1] == 0x90, "no EMCY 0x9000");
    CHECK_EQ(th_sdo_write(NODE, 0x2130, 1, 1, 1), 0x08000022u);
    th.interlock = true;
    th_wait_ms(2);
    CHECK_EQ(th_sdo_write(NODE, 0x2130, 1, 1, 1), 0);
}

static void test_reset_communication_restores_comm_defaults_only(void)
{
    th_power_on(NODE);
    CHECK_EQ(th_sdo_write(NODE, 0x1017, 0, 250, 2), 0);
    CHECK_EQ(th_sdo_write(NODE, 0x2100, 1, 1000, 2), 0);
    can_frame_t f = {.id = 0, .dlc = 2, .data = {0x82, NODE}};
    th_rx(&f);
    uint32_t v = 0;
    CHECK_EQ(th_sdo_read(NODE, 0x1017, 0, &v), 0);
    CHECK_EQ(v, 1000);
    CHECK_EQ(th_sdo_read(NODE, 0x2100, 1, &v), 0);
    CHECK_EQ(v, 1000); /* application object kept */
    f.data[0] = 0x81;
    th_rx(&f);
    CHECK_EQ(th_sdo_read(NODE, 0x2100, 1, &v), 0);
    CHECK_EQ(v, 2000); /* reset node: everything to defaults */
}

static void test_gain_thresholds_keep_hysteresis(void)
{
    th_power_on(NODE);
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 5, 800000, 4), 0x06090030u); /* up x 10 >= down */
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 5, 500000, 4), 0);
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 1, 1, 1), 0);  /* manual */
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 2, 5, 1), 0);
    CHECK_EQ(th.gain, 5);
}

static void test_manual_gain_change_waits_for_the_conversion_boundary(void)
{
    th_power_on(NODE);
    start_node();
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 1, 1, 1), 0); /* manual, ADC idle: at once */
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 2, 2, 1), 0);
    CHECK_EQ(th.gain, 2);
    CHECK_EQ(th_sdo_write(NODE, 0x2100, 2, 1, 1), 0); /* free-running, 500 us conversions */
    th_wait_ms(5);
    th.time_us += 100;                                 /* inside a conversion */
    CHECK_EQ(th_sdo_write(NODE, 0x2120, 2, 5, 1), 0);
    CHECK(th.gain == 2, "the stage changed to %u in the middle of a conversion", th.gain);
    th.n_frames = 0;
    th_wait_ms(5);
    CHECK_EQ(th.gain, 5);
    int stages[32], settling[32], n = 0;
    for (unsigned i = 0; i < th.n_frames && n < 32; i++)
        if (th.frames[i].id == 0x290) {
            stages[n] = th.frames[i].data[1] & 0x07;
            settling[n++] = (th.frames[i].data[1] & 0x10) != 0;
        }
    CHECK(n >= 4, "only %d samples", n);
    /* the conversion under way at the write, and any still queued, keep stage 2; then 5, settling */
    int k = 0;
    while (k < n && stages[k] == 2)
        k++;
    CHECK(k >= 1 && k < n, "stages after the write: %d of %d samples at stage 2", k, n);
    for (int i = k; i < n; i++)
        CHECK(stages[i] == 5, "sample %d after the switch at stage %d", i, stages[i]);
    CHECK(k < n && settling[k], "the first sample at the new stage is not flagged settling");
}

/* EMCY frames with `code` in th.frames[from..]. */
static int count_emcy(uint16_t code, unsigned from)
{
    int n = 0;
    for (unsigned i = from; i < th.n_frames; i++)
        n += th.frames[i].id == 0x080 + NODE && (th.frames[i].data[0] | th.frames[i].data[1] << 8) == code;
    return n;
}

static uint32_t emcy_u32(const can_frame_t *f) { return f->data[3] | f->data[4] << 8 | f->data[5] << 16 | (uint32_t)f->data[6] << 24; }

static void test_adc_absent_raises_emcy_5010_again_after_resets(void)
{
    th_power_on(NODE);
    app_on_adc_fault(APP_ADC_ABSENT, 0);
    th_wait_ms(2);
    CHECK_EQ(count_emcy(0x5010, 0), 1);
    const can_frame_t *f = last_frame(0x090);
    CHECK(f && f->dlc == 8 && f->data[2] == 0x01, "EMCY 0x5010 must carry error register 0x01 (generic)");
    uint32_t v = 0;
    CHECK_EQ(th_sdo_read(NODE, 0x1001, 0, &v), 0);
    CHECK_EQ(v, 0x01);
    CHECK_EQ(th_sdo_read(NODE, 0x2125, 1, &v), 0);
    CHECK_EQ(v, 0); /* 0x2125:01 present = 0 */
    CHECK_EQ(th_sdo_read(NODE, 0x1003, 1, &v), 0);
    CHECK_EQ(v & 0xFFFFu, 0x5010);
    app_on_adc_fault(APP_ADC_ABSENT, 0); /* the port repeats it while it lasts: no new EMCY */
    th_wait_ms(5);
    CHECK_EQ(count_emcy(0x5010, 0), 1);
    /* reset communication clears the active errors: the condition is raised again */
    unsigned n0 = th.n_frames;
    can_frame_t r = {.id = 0, .dlc = 2, .data = {0x82, NODE}};
    th_rx(&r);
    th_wait_ms(2);
    CHECK_EQ(count_emcy(0x5010, n0), 1);
    /* reset node forgets it until the port reports it again */
    n0 = th.n_frames;
    r.data[0] = 0x81;
    th_rx(&r);
    th_wait_ms(2);
    CHECK_EQ(count_emcy(0x5010, n0), 0);
    app_on_adc_fault(APP_ADC_ABSENT, 0);
    th_wait_ms(2);
    CHECK_EQ(count_emcy(0x5010, n0), 1);
    /* the boot-up comes before the EMCY */
    unsigned boot = th.n_frames, emcy = th.n_frames;
    for (unsigned i = n0; i < th.n_frames; i++) {
        if (th.frames[i].id == 0x700 + NODE && boot == th.n_frames)
            boot = i;
        if (th.frames[i].id == 0x080 + NODE && emcy == th.n_frames)
            emcy = i;
    }
    CHECK(boot < emcy, "boot-up at %u, EMCY at %u", boot, emcy);
}

static void test_adc_crc_errors_are_rate_limited_emcy_5020(void)
{
    th_power_on(NODE);
    th.n_frames = 0;
    app_on_adc_fault(APP_ADC_CRC_ERRORS, 3);
    th_wait_ms(1);
    CHECK_EQ(count_emcy(0x5020, 0), 1); /* the first at once */
    const can_frame_t *f = last_frame(0x090);
    CHECK(f && emcy_u32(f) == 3, "first EMCY 0x5020 must count 3 errors");
    CHECK(f && f->data[2] == 0x01, "EMCY 0x5020 must carry the generic bit");
    uint32_t v = 1;
    CHECK_EQ(th_sdo_read(NODE, 0x1001, 0, &v), 0);
    CHECK_EQ(v, 0); /* an event: nothing stays active */
    /* a noisy line: errors every millisecond for 3.5 s */
    for (int ms = 0; ms < 3500; ms++) {
        app_on_adc_fault(APP_ADC_CRC_ERRORS, 7);
        th_wait_ms(1);
    }
    int n = count_emcy(0x5020, 0);
    CHECK(n == 4, "%d EMCYs 0x5020 in 3.5 s of errors (first + one per second expected)", n);
    f = last_frame(0x090);
    CHECK(f && emcy_u32(f) == 7000, "a later EMCY counts the errors of its second: %u", f ? emcy_u32(f) : 0);
    /* the rest is reported once the second is over, then quiet */
    th_wait_ms(1000);
    CHECK_EQ(count_emcy(0x5020, 0), 5);
    uint32_t sent = 0;
    for (unsigned i = 0; i < th.n_frames; i++)
        if (th.frames[i].id == 0x090 && th.frames[i].data[0] == 0x20 && th.frames[i].data[1] == 0x50)
            sent += emcy_u32(&th.frames[i]);
    CHECK_EQ(sent, 3u + 3500u * 7u); /* every error counted exactly once */
    CHECK_EQ(th_sdo_read(NODE, 0x2125, 2, &v), 0);
    CHECK_EQ(v, 3u + 3500u * 7u); /* 0x2125:02 counts them too */
    th_wait_ms(3000);
    CHECK_EQ(count_emcy(0x5020, 0), 5);
    /* after a quiet second the next error goes out at once again */
    app_on_adc_fault(APP_ADC_CRC_ERRORS, 1);
    th_wait_ms(1);
    CHECK_EQ(count_emcy(0x5020, 0), 6);
    /* missed conversions: their own code and their own limit */
    app_on_adc_fault(APP_ADC_MISSED, 2);
    th_wait_ms(1);
    CHECK_EQ(count_emcy(0x5030, 0), 1);
    f = last_frame(0x090);
    CHECK(f && emcy_u32(f) == 2, "EMCY 0x5030 must count 2 missed conversions");
    CHECK_EQ(th_sdo_read(NODE, 0x2125, 3, &v), 0);
    CHECK_EQ(v, 2);
    CHECK_EQ(th_sdo_read(NODE, 0x2125, 1, &v), 0);
    CHECK_EQ(v, 1); /* present: only ABSENT says otherwise */
}

void run_service_tests(void);
void run_service_tests(void)
{
    mt_run("pdo: mapping follows the CiA 301 procedure and its abort codes", test_pdo_mapping_follows_the_cia301_procedure);
    mt_run("pdo: the statusword TPDO, once enabled, is sent on change only", test_statusword_tpdo_sends_on_change_when_enabled);
    mt_run("acq: FIFO overflow is counted, flagged in the next sample and sent as EMCY", test_fifo_overflow_is_counted_flagged_and_reported);
    mt_run("io: an open interlock closes the shutter and refuses opening", test_interlock_closes_shutter_and_blocks_opening);
    mt_run("nmt: reset communication restores 0x1000-0x1FFF only", test_reset_communication_restores_comm_defaults_only);
    mt_run("gain: thresholds keep their hysteresis; manual stage selects at once (ADC idle)", test_gain_thresholds_keep_hysteresis);
    mt_run("gain: a manual stage written while converting switches between conversions", test_manual_gain_change_waits_for_the_conversion_boundary);
    mt_run("adc: an absent ADC raises EMCY 0x5010 after the boot-up, and again after resets", test_adc_absent_raises_emcy_5010_again_after_resets);
    mt_run("adc: CRC errors are EMCY 0x5020 at once, then at most one per second", test_adc_crc_errors_are_rate_limited_emcy_5020);
}
