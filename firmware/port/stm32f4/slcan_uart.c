/* slcan_uart.c -- USART1, 8N1, interrupt driven (pins and rate in board.h).
 *
 * The interrupt has the highest priority and is never masked by the core's
 * critical sections, so at 921600 Bd (10.9 us per byte, one byte of hardware
 * buffer) no received byte is lost to a long step tick or conversion.  It only
 * moves bytes; lines are parsed in the main loop (slcan.c). */
#include "slcan_uart.h"

#include <string.h>

#include "board.h"
#include "gpio.h"
#include "irq.h"
#include "regs_rcc.h"
#include "regs_usart.h"
#include "vectors.h"

#define RX_RING 256u   /* power of two */
#define REPLY_SLOTS 8u /* power of two */

typedef struct {
    uint8_t len;
    char c[SLCAN_LINE_MAX];
} line_t;

static struct {
    volatile uint8_t rx[RX_RING];
    volatile uint32_t rx_head, rx_tail;
    volatile bool rx_loss;
    line_t frame[SLCAN_FRAME_SLOTS];
    volatile uint32_t frame_head, frame_tail;
    line_t reply[REPLY_SLOTS];
    volatile uint32_t reply_head, reply_tail;
    const line_t *cur;      /* line being written, owned by the interrupt */
    bool cur_is_frame;
    uint8_t pos;
    volatile bool open;
} s;

/* USART1 at `baud` from `pclk_hz`, 8N1, receive interrupt on. */
void slcan_uart_init(uint32_t pclk_hz, uint32_t baud)
{
    RCC->APB2ENR |= RCC_APB2ENR_USART1EN;
    (void)RCC->APB2ENR;
    gpio_alternate(BOARD_UART_PORT, BOARD_UART_TX_PIN, BOARD_UART_AF, GPIO_PULL_NONE, GPIO_SPEED_HIGH);
    gpio_alternate(BOARD_UART_PORT, BOARD_UART_RX_PIN, BOARD_UART_AF, GPIO_PULL_UP, GPIO_SPEED_HIGH);
    USART1->CR1 = 0;
    USART1->BRR = (pclk_hz + baud / 2u) / baud; /* 16x oversampling: mantissa.fraction = pclk / baud */
    USART1->CR3 = 0;
    USART1->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    irq_enable(IRQ_USART1, IRQ_PRIO_UART);
}

/* Takes one byte from the receive ring (main loop). */
int slcan_uart_getc(void)
{
    uint32_t t = s.rx_tail;
    if (t == s.rx_head)
        return -1;
    int c = s.rx[t % RX_RING];
    s.rx_tail = t + 1u;
    return c;
}

/* Reports and clears a loss of received bytes. */
bool slcan_uart_take_rx_loss(void)
{
    if (!s.rx_loss)
        return false;
    s.rx_loss = false;
    return true;
}

static void fill(void);

/* Starts transmission from the main loop: fills the transmitter now, with the
 * USART interrupt held off so the two never write DR over each other. */
static void kick(void)
{
    uint32_t primask;
    __asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    fill();
    __asm volatile("msr primask, %0" ::"r"(primask) : "memory");
}

/* Copies a frame line into the next free slot and starts sending if open. */
bool slcan_uart_put_frame(const char *line, unsigned len)
{
    uint32_t h = s.frame_head;
    if (h - s.frame_tail >= SLCAN_FRAME_SLOTS || len > SLCAN_LINE_MAX)
        return false;
    line_t *l = &s.frame[h % SLCAN_FRAME_SLOTS];
    memcpy(l->c, line, len);
    l->len = (uint8_t)len;
    s.frame_head = h + 1u;
    if (s.open)
        kick();
    return true;
}

/* Copies a reply line into the reply queue and starts sending. */
void slcan_uart_put_reply(const char *line, unsigned len)
{
    uint32_t h = s.reply_head;
    if (h - s.reply_tail >= REPLY_SLOTS || len > SLCAN_LINE_MAX)
        return;
    line_t *l = &s.reply[h % REPLY_SLOTS];
    memcpy(l->c, line, len);
    l->len = (uint8_t)len;
    s.reply_head = h + 1u;
    kick();
}

/* Lets frame lines flow (open) or holds them (closed). */
void slcan_uart_set_open(bool open)
{
    s.open = open;
    if (open)
        kick();
}

/* Count of frame lines completely written to the wire. */
uint32_t slcan_uart_frames_sent(void) { return s.frame_tail; }
/* Whether every frame slot is taken. */
bool slcan_uart_frames_full(void) { return s.frame_head - s.frame_tail >= SLCAN_FRAME_SLOTS; }

/* Next byte for the wire: replies between lines first, frames while open; -1 if none. */
static int next_byte(void)
{
    if (!s.cur) {
        if (s.reply_tail != s.reply_head) {
            s.cur = &s.reply[s.reply_tail % REPLY_SLOTS];
            s.cur_is_frame = false;
        } else if (s.open && s.frame_tail != s.frame_head) {
            s.cur = &s.frame[s.frame_tail % SLCAN_FRAME_SLOTS];
            s.cur_is_frame = true;
        } else {
            return -1;
        }
        s.pos = 0;
    }
    int b = (uint8_t)s.cur->c[s.pos++];
    if (s.pos >= s.cur->len) {
        if (s.cur_is_frame)
            s.frame_tail++;
        else
            s.reply_tail++;
        s.cur = 0;
    }
    return b;
}

/* Writes bytes while the transmitter has room (TXE) and keeps the TXE interrupt
 * on while more wait.  On silicon that is one or two bytes per call and the
 * interrupt does the rest; QEMU 7.2's USART transmits synchronously, always
 * shows TXE and never raises the TXE interrupt, so there the call drains all. */
static void fill(void)
{
    while (USART1->SR & USART_SR_TXE) {
        int b = next_byte();
        if (b < 0) {
            USART1->CR1 &= ~USART_CR1_TXEIE;
            return;
        }
        USART1->DR = (uint32_t)b;
    }
    USART1->CR1 |= USART_CR1_TXEIE;
}

/* USART1: a received byte, an error, or room for the next byte out. */
void USART1_IRQHandler(void)
{
    uint32_t sr = USART1->SR;
    if (sr & (USART_SR_RXNE | USART_SR_ORE | USART_SR_FE | USART_SR_NF)) {
        uint8_t b = (uint8_t)USART1->DR; /* SR then DR clears the error flags */
        if (sr & (USART_SR_ORE | USART_SR_FE))
            s.rx_loss = true;
        if (sr & USART_SR_RXNE) {
            uint32_t h = s.rx_head;
            if (h - s.rx_tail < RX_RING) {
                s.rx[h % RX_RING] = b;
                s.rx_head = h + 1u;
            } else {
                s.rx_loss = true;
            }
        }
    }
    if ((sr & USART_SR_TXE) && (USART1->CR1 & USART_CR1_TXEIE))
        fill();
}
