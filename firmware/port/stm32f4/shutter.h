/* shutter.h -- shutter output, safety interlock and lamp-ready inputs. */
#ifndef SHUTTER_H
#define SHUTTER_H

/* Configures the interlock's EXTI line (the pins are set by gpio_board_init). */
void shutter_init(void);

#endif
