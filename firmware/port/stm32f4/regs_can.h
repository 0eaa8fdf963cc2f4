/* regs_can.h -- STM32F405 bxCAN (RM0090 section 32): CAN1 with its three
 * transmit mailboxes, two receive FIFOs and the filter banks. */
#ifndef REGS_CAN_H
#define REGS_CAN_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t IR, DTR, DLR, DHR; /* identifier, length/time, data low, data high */
} can_mailbox_t;

typedef struct {
    volatile uint32_t FR1, FR2;
} can_filter_t;

typedef struct {
    volatile uint32_t MCR, MSR, TSR, RF0R, RF1R, IER, ESR, BTR;
    volatile uint32_t reserved0[88];
    can_mailbox_t TX[3];            /* 0x180 */
    can_mailbox_t RX[2];            /* 0x1B0 */
    volatile uint32_t reserved1[12];
    volatile uint32_t FMR, FM1R, reserved2, FS1R, reserved3, FFA1R, reserved4, FA1R; /* 0x200 */
    volatile uint32_t reserved5[8];
    can_filter_t FILTER[28];        /* 0x240 */
} can_regs_t;
#define CAN1 ((can_regs_t *)0x40006400u)

#define CAN_MCR_INRQ (1u << 0)
#define CAN_MCR_SLEEP (1u << 1)
#define CAN_MCR_TXFP (1u << 2)
#define CAN_MCR_ABOM (1u << 6)
#define CAN_MCR_RESET (1u << 15)
#define CAN_MSR_INAK (1u << 0)
#define CAN_MSR_SLAK (1u << 1)
#define CAN_TSR_RQCP(n) (1u << (8u * (n)))
#define CAN_TSR_ABRQ(n) (1u << (8u * (n) + 7u))
#define CAN_TSR_TME(n) (1u << (26u + (n)))
#define CAN_RF0R_FMP0_MASK 0x3u
#define CAN_RF0R_FULL0 (1u << 3)
#define CAN_RF0R_FOVR0 (1u << 4)
#define CAN_RF0R_RFOM0 (1u << 5)
#define CAN_IER_TMEIE (1u << 0)
#define CAN_IER_FMPIE0 (1u << 1)
#define CAN_IER_FOVIE0 (1u << 3)
#define CAN_IER_EPVIE (1u << 9)
#define CAN_IER_BOFIE (1u << 10)
#define CAN_IER_ERRIE (1u << 15)
#define CAN_ESR_EPVF (1u << 1)
#define CAN_ESR_BOFF (1u << 2)
#define CAN_BTR_BRP_SHIFT 0u
#define CAN_BTR_TS1_SHIFT 16u
#define CAN_BTR_TS2_SHIFT 20u
#define CAN_BTR_SJW_SHIFT 24u
#define CAN_TIR_TXRQ (1u << 0)
#define CAN_IR_RTR (1u << 1)
#define CAN_IR_IDE (1u << 2)
#define CAN_IR_STID_SHIFT 21u
#define CAN_FMR_FINIT (1u << 0)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(can_regs_t, TX) == 0x180, "can_regs_t.TX offset");
_Static_assert(offsetof(can_regs_t, RX) == 0x1B0, "can_regs_t.RX offset");
_Static_assert(offsetof(can_regs_t, FMR) == 0x200, "can_regs_t.FMR offset");
_Static_assert(offsetof(can_regs_t, FS1R) == 0x20C, "can_regs_t.FS1R offset");
_Static_assert(offsetof(can_regs_t, FFA1R) == 0x214, "can_regs_t.FFA1R offset");
_Static_assert(offsetof(can_regs_t, FA1R) == 0x21C, "can_regs_t.FA1R offset");
_Static_assert(offsetof(can_regs_t, FILTER) == 0x240, "can_regs_t.FILTER offset");
_Static_assert(offsetof(can_regs_t, BTR) == 0x1C, "can_regs_t.BTR offset");

#endif
