/* io.c -- shutter and safety inputs. */
#include "io.h"

#include "emcy.h"
#include "hal.h"
#include "od.h"

static void set_shutter(int open)
{
    hal_shutter(open != 0);
    g_od.shutter.state = (uint8_t)(open != 0);
}

static uint32_t on_shutter(uint16_t id, int64_t v)
{
    (void)id;
    if (v == 1 && !hal_interlock_closed())
        return SDO_ABORT_STATE;
    set_shutter((int)v);
    return 0;
}

static const od_hook_t k_shutter = {0, on_shutter};

void io_init(void)
{
    set_shutter(0);
    g_od.shutter.command = 0;
    od_set_hook(ODE_SHUTTER_COMMAND, &k_shutter);
    io_poll();
}

void io_close_shutter(void)
{
    set_shutter(0);
    g_od.shutter.command = 0;
}

void io_poll(void)
{
    int closed = hal_interlock_closed();
    g_od.inputs.interlock_closed = (uint8_t)closed;
    g_od.inputs.lamp_ready = (uint8_t)hal_lamp_ready();
    if (!closed) {
        if (g_od.shutter.state)
            io_close_shutter();
        uint8_t info[5] = {1, 0, 0, 0, 0};
        emcy_raise(EMCY_INTERLOCK, info);
    } else {
        emcy_clear(EMCY_INTERLOCK);
    }
}
