/* watchdog.c -- IWDG on the 32 kHz LSI, 0.5 s.  After a watchdog reset the
 * drivers come up disabled and the shutter closed (board.h), and the node sends
 * a new boot-up, which a host sees. */
#include "watchdog.h"

#include "regs_iwdg.h"

#define PRESCALER_DIV32 3u /* 32 kHz / 32 = 1 kHz */
#define RELOAD_MS 500u

/* Starts the IWDG with a 0.5 s timeout. */
void watchdog_start(void)
{
    IWDG->KR = IWDG_KEY_START; /* starts the LSI too */
    IWDG->KR = IWDG_KEY_UNLOCK;
    IWDG->PR = PRESCALER_DIV32;
    IWDG->RLR = RELOAD_MS;
    IWDG->KR = IWDG_KEY_REFRESH;
}

/* Reloads the IWDG counter (main loop). */
void watchdog_kick(void) { IWDG->KR = IWDG_KEY_REFRESH; }
