/* slcan_uart.h -- USART1 for the SLCAN link: received bytes into a ring, lines
 * out of two queues (command replies, always sent; CAN frames, sent only while
 * the SLCAN channel is open and held until then, as a CAN controller holds a
 * frame nobody acknowledges). */
#ifndef SLCAN_UART_H
#define SLCAN_UART_H

#include <stdbool.h>
#include <stdint.h>

#define SLCAN_LINE_MAX 28u    /* "t" + 3 id + 1 dlc + 16 data + 4 time stamp + CR = 26 */
#define SLCAN_FRAME_SLOTS 16u /* frame lines waiting for the wire: the link's "mailboxes" */

void slcan_uart_init(uint32_t pclk_hz, uint32_t baud);
/* Next received byte, or -1. */
int slcan_uart_getc(void);
/* true once per loss of received bytes (USART overrun or ring full). */
bool slcan_uart_take_rx_loss(void);
/* Queues a frame line; false if every slot is taken. */
bool slcan_uart_put_frame(const char *line, unsigned len);
/* Queues a reply line; dropped if the reply queue is full. */
void slcan_uart_put_reply(const char *line, unsigned len);
/* Frame lines may flow (channel open) or must wait. */
void slcan_uart_set_open(bool open);
/* Frame lines written to the wire since start-up. */
uint32_t slcan_uart_frames_sent(void);
bool slcan_uart_frames_full(void);

#endif
