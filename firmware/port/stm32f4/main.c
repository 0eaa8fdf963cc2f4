/* main.c -- boot order and the main loop of the STM32F4 board.
 *
 * Clocks first, then the safe states of every output, the device clock (which
 * needs SysTick before the step tick takes it), the inputs, the ADC, the links,
 * and the firmware core.  The main loop never sleeps: it moves SLCAN lines,
 * follows the CAN controller's state, reports ADC faults and gives the core the time
 * that passed. */
#include "adc_drdy.h"
#include "app.h"
#include "board.h"
#include "bxcan.h"
#include "can_link.h"
#include "clock.h"
#include "gpio.h"
#include "hal.h"
#include "irq.h"
#include "shutter.h"
#include "slcan.h"
#include "slcan_uart.h"
#include "stepper_timer.h"
#include "switches.h"
#include "timer_us.h"
#include "vectors.h"
#include "watchdog.h"

#define LED_HALF_PERIOD_US 500000u      /* 1 Hz: clock from the crystal */
#define LED_HALF_PERIOD_FAST_US 125000u /* 4 Hz: running on a fallback clock */

/* Blinks the status LED; fast when the clock is not the crystal's PLL. */
static void led_poll(uint32_t now, const clock_info_t *clk)
{
    static uint32_t last;
    static bool on;
    uint32_t half = clk->source == CLOCK_PLL_HSE || clk->source == CLOCK_FIXED ? LED_HALF_PERIOD_US
                                                                                : LED_HALF_PERIOD_FAST_US;
    if (now - last >= half) {
        last = now;
        on = !on;
        gpio_write(BOARD_LED_PORT, BOARD_LED_PIN, on);
    }
}

/* The main loop never sleeps, so timed work the core announces is reached anyway. */
void hal_request_wakeup(uint32_t delay_us) { (void)delay_us; }

/* Boots the board and runs the main loop forever. */
int main(void)
{
    clock_init();
    const clock_info_t *clk = clock_info();
    irq_init();
    gpio_board_init();
    timer_us_init(clk->core_hz);
    stepper_timer_init(clk->core_hz);
    watchdog_start();
    switches_init();
    shutter_init();
    adc_init(clk);
    slcan_uart_init(clk->apb2_hz, BOARD_SLCAN_BAUD);
    slcan_init(&can_link_slcan_events);
    can_link_init(bxcan_init(clk->apb1_hz));
    app_init(BOARD_NODE_ID);
    uint32_t last = hal_time_us();
    for (;;) {
        watchdog_kick();
        slcan_poll();
        bxcan_poll();
        adc_poll();
        uint32_t now = hal_time_us();
        app_process(now - last);
        last = now;
        led_poll(now, clk);
    }
}
