/* bxcan.c -- the bxCAN driver (CAN1, pins in board.h).
 *
 * Bit timing: 1 Mbit/s from PCLK1 with the sample point nearest 87.5 % (CiA 301);
 * at 42 MHz that is BRP 3, 14 time quanta, TS1 11, TS2 2: 85.7 %.  Filter bank 0
 * passes standard data frames only (IDE and RTR must be 0); identifiers are the
 * core's to sort, because RPDO COB-IDs change at run time.  Transmit order is
 * chronological (TXFP 1): can_tx_pump fills all three mailboxes, and by identifier
 * (TXFP 0) frames of one identifier -- SDO block-upload segments on 0x590, the
 * sample PDOs -- leave by mailbox number, not in the order queued.  Bus-off is left to the core (ABOM 0): it
 * calls hal_can_recover(), which restarts the controller.  The error state has
 * no interrupt for the way back to error-active, so it is followed by polling. */
#include "bxcan.h"

#include "app.h"
#include "board.h"
#include "gpio.h"
#include "hal.h"
#include "irq.h"
#include "regs_can.h"
#include "regs_rcc.h"
#include "vectors.h"

#define BITRATE 1000000u
#define MODE_TIMEOUT_US 2000u /* INAK follows INRQ within one frame (<= 135 us) */
#define FILTER_STD_DATA_MASK (CAN_IR_IDE | CAN_IR_RTR)

static struct {
    volatile bxcan_state_t state;
    uint8_t reported;  /* APP_CAN_* last reported to the core */
} s;

/* Waits until the MSR bits in `mask` read `want`, at most MODE_TIMEOUT_US. */
static bool wait_msr(uint32_t mask, uint32_t want)
{
    uint32_t t0 = hal_time_us();
    while ((CAN1->MSR & mask) != want)
        if (hal_time_us() - t0 > MODE_TIMEOUT_US)
            return false;
    return true;
}

/* BTR for 1 Mbit/s: the quanta count (8..25) that divides PCLK1 and puts the
 * sample point nearest 87.5 % within TS1 <= 16, TS2 <= 8. */
static uint32_t bit_timing(uint32_t pclk)
{
    uint32_t best = 0, best_err = UINT32_MAX;
    for (uint32_t tq = 25; tq >= 8; tq--) {
        if (pclk % (tq * BITRATE))
            continue;
        uint32_t brp = pclk / (tq * BITRATE);
        uint32_t ts2 = (tq + 4u) / 8u;          /* round(tq / 8) */
        uint32_t ts1 = tq - 1u - ts2;
        if (brp > 1024u || ts1 > 16u || ts2 > 8u || ts2 < 1u)
            continue;
        uint32_t sp = 1000u * (1u + ts1) / tq, err = sp > 875u ? sp - 875u : 875u - sp;
        if (err < best_err) {
            best_err = err;
            best = ((brp - 1u) << CAN_BTR_BRP_SHIFT) | ((ts1 - 1u) << CAN_BTR_TS1_SHIFT) |
                   ((ts2 - 1u) << CAN_BTR_TS2_SHIFT) | (0u << CAN_BTR_SJW_SHIFT);
        }
    }
    return best;
}

/* Clock, pins, bit timing, filter bank 0, interrupts; then joins the bus. */
bool bxcan_init(uint32_t apb1_hz)
{
    RCC->APB1ENR |= RCC_APB1ENR_CAN1EN;
    (void)RCC->APB1ENR;
    gpio_alternate(BOARD_CAN_PORT, BOARD_CAN_RX_PIN, BOARD_CAN_AF, GPIO_PULL_UP, GPIO_SPEED_HIGH);
    gpio_alternate(BOARD_CAN_PORT, BOARD_CAN_TX_PIN, BOARD_CAN_AF, GPIO_PULL_NONE, GPIO_SPEED_HIGH);
    CAN1->MCR = CAN_MCR_INRQ; /* leave sleep, request initialisation */
    if (!wait_msr(CAN_MSR_INAK | CAN_MSR_SLAK, CAN_MSR_INAK)) {
        s.state = BXCAN_ABSENT;
        return false;
    }
    uint32_t btr = bit_timing(apb1_hz);
    if (btr == 0) {
        /* no prescaler makes 1 Mbit/s from this APB1 clock (the HSI-only fallback runs it at
         * 4 MHz): stay off the bus rather than talk at a wrong bit rate; the serial link
         * (SLCAN) still carries the frames */
        CAN1->MCR = CAN_MCR_SLEEP;
        s.state = BXCAN_ABSENT;
        return false;
    }
    CAN1->BTR = btr;
    /* mailboxes leave in the order they were requested (see the top of this file): the
     * core queues frames in the order the bus must carry them */
    CAN1->MCR |= CAN_MCR_TXFP;
    CAN1->FMR |= CAN_FMR_FINIT;
    CAN1->FA1R &= ~1u;
    CAN1->FS1R |= 1u;    /* bank 0: one 32-bit filter */
    CAN1->FM1R &= ~1u;   /* identifier-mask mode */
    CAN1->FFA1R &= ~1u;  /* to FIFO 0 */
    CAN1->FILTER[0].FR1 = 0;
    CAN1->FILTER[0].FR2 = FILTER_STD_DATA_MASK;
    CAN1->FA1R |= 1u;
    CAN1->FMR &= ~CAN_FMR_FINIT;
    CAN1->IER = CAN_IER_TMEIE | CAN_IER_FMPIE0 | CAN_IER_FOVIE0;
    irq_enable(IRQ_CAN1_TX, IRQ_PRIO_CAN);
    irq_enable(IRQ_CAN1_RX0, IRQ_PRIO_CAN);
    s.reported = APP_CAN_ERROR_ACTIVE;
    s.state = BXCAN_DETACHED;
    bxcan_attach();
    return true;
}

/* Where the controller is: absent, off the bus, joining, online. */
bxcan_state_t bxcan_state(void) { return s.state; }

/* Leaves initialisation mode: the controller joins after 11 recessive bits. */
void bxcan_attach(void)
{
    if (s.state == BXCAN_ABSENT)
        return;
    CAN1->MCR &= ~CAN_MCR_INRQ;
    s.state = BXCAN_SYNCING;
}

/* Aborts pending mailboxes and holds the controller in initialisation mode. */
void bxcan_detach(void)
{
    if (s.state == BXCAN_ABSENT)
        return;
    CAN1->TSR = CAN_TSR_ABRQ(0) | CAN_TSR_ABRQ(1) | CAN_TSR_ABRQ(2);
    CAN1->MCR |= CAN_MCR_INRQ;
    wait_msr(CAN_MSR_INAK, CAN_MSR_INAK);
    s.state = BXCAN_DETACHED;
}

/* Follows joining and the error state (ESR) and reports changes to the core. */
void bxcan_poll(void)
{
    if (s.state == BXCAN_SYNCING && !(CAN1->MSR & CAN_MSR_INAK))
        s.state = BXCAN_ONLINE;
    if (s.state != BXCAN_ONLINE && s.state != BXCAN_SYNCING)
        return;
    uint32_t esr = CAN1->ESR;
    uint8_t now = (esr & CAN_ESR_BOFF) ? APP_CAN_BUS_OFF : (esr & CAN_ESR_EPVF) ? APP_CAN_ERROR_PASSIVE
                                                                                : APP_CAN_ERROR_ACTIVE;
    if (now != s.reported) {
        s.reported = now;
        app_on_can_error(now);
    }
}

/* Copies a frame into the first empty transmit mailbox and requests transmission. */
bool bxcan_send(const can_frame_t *f)
{
    if (s.state != BXCAN_ONLINE && s.state != BXCAN_SYNCING)
        return false;
    uint32_t tsr = CAN1->TSR;
    unsigned mb;
    if (tsr & CAN_TSR_TME(0))
        mb = 0;
    else if (tsr & CAN_TSR_TME(1))
        mb = 1;
    else if (tsr & CAN_TSR_TME(2))
        mb = 2;
    else
        return false;
    const uint8_t *d = f->data;
    can_mailbox_t *m = &CAN1->TX[mb];
    m->DTR = f->dlc & 0xFu;
    m->DLR = (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
    m->DHR = (uint32_t)d[4] | ((uint32_t)d[5] << 8) | ((uint32_t)d[6] << 16) | ((uint32_t)d[7] << 24);
    m->IR = ((uint32_t)(f->id & 0x7FFu) << CAN_IR_STID_SHIFT) | CAN_TIR_TXRQ;
    return true;
}

/* After bus-off: re-enters and leaves initialisation mode (ABOM is off). */
void bxcan_recover(void)
{
    if (!(CAN1->ESR & CAN_ESR_BOFF) || s.state == BXCAN_ABSENT || s.state == BXCAN_DETACHED)
        return;
    CAN1->MCR |= CAN_MCR_INRQ;
    wait_msr(CAN_MSR_INAK, CAN_MSR_INAK);
    CAN1->MCR &= ~CAN_MCR_INRQ; /* the controller now waits 128 x 11 recessive bits */
    s.state = BXCAN_SYNCING;
}

/* A transmit mailbox completed (sent or aborted). */
void CAN1_TX_IRQHandler(void)
{
    CAN1->TSR = CAN_TSR_RQCP(0) | CAN_TSR_RQCP(1) | CAN_TSR_RQCP(2);
    app_on_can_tx_done();
}

/* Frames in receive FIFO 0, or its overrun. */
void CAN1_RX0_IRQHandler(void)
{
    while (CAN1->RF0R & CAN_RF0R_FMP0_MASK) {
        const can_mailbox_t *m = &CAN1->RX[0];
        uint32_t ir = m->IR, dlc = m->DTR & 0xFu, lo = m->DLR, hi = m->DHR;
        CAN1->RF0R = CAN_RF0R_RFOM0;
        if (ir & (CAN_IR_IDE | CAN_IR_RTR))
            continue;
        can_frame_t f = {.id = (uint16_t)(ir >> CAN_IR_STID_SHIFT), .dlc = (uint8_t)(dlc > 8u ? 8u : dlc)};
        for (unsigned i = 0; i < 4; i++) {
            f.data[i] = (uint8_t)(lo >> (8u * i));
            f.data[4 + i] = (uint8_t)(hi >> (8u * i));
        }
        app_on_can_rx(&f);
    }
    if (CAN1->RF0R & CAN_RF0R_FOVR0) {
        CAN1->RF0R = CAN_RF0R_FOVR0;
        app_on_can_error(APP_CAN_RX_OVERRUN);
    }
}
