/* watchdog.h -- independent watchdog: resets the MCU if the main loop stalls. */
#ifndef WATCHDOG_H
#define WATCHDOG_H

void watchdog_start(void);
void watchdog_kick(void);

#endif
