/* regs_usart.h -- STM32F405 USART (RM0090 section 30): USART1, the SLCAN link. */
#ifndef REGS_USART_H
#define REGS_USART_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint32_t SR, DR, BRR, CR1, CR2, CR3, GTPR;
} usart_regs_t;
#define USART1 ((usart_regs_t *)0x40011000u)

#define USART_SR_FE (1u << 1)
#define USART_SR_NF (1u << 2)
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_UE (1u << 13)
#define USART_CR3_EIE (1u << 0)

/* offsets as RM0090 / the ARMv7-M ARM give them */
_Static_assert(offsetof(usart_regs_t, BRR) == 0x8, "usart_regs_t.BRR offset");
_Static_assert(offsetof(usart_regs_t, CR1) == 0xC, "usart_regs_t.CR1 offset");
_Static_assert(offsetof(usart_regs_t, CR3) == 0x14, "usart_regs_t.CR3 offset");

#endif
