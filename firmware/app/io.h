/* io.h -- shutter output, safety interlock and lamp-ready inputs.
 * The shutter opens only while the interlock is closed; an opening interlock
 * closes it at once and raises EMCY 0x9000 until the loop is closed again. */
#ifndef IO_H
#define IO_H

void io_init(void);
void io_poll(void);
void io_close_shutter(void);

#endif
