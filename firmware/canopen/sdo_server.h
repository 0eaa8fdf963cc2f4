/* sdo_server.h -- SDO server (CiA 301): expedited and segmented transfers both ways,
 * block upload with CRC for bulk reads (the stored EDS, 0x1021).  Every bad request
 * is answered with its abort code. */
#ifndef SDO_SERVER_H
#define SDO_SERVER_H

#include <stdint.h>

#include "can_frame.h"

/* A transfer with no request from the client for this long is aborted (0x05040000). */
#define SDO_TIMEOUT_US 1000000u

void sdo_init(uint8_t node_id);
void sdo_on_frame(const can_frame_t *f);
/* Sends block-upload segments as the transmit queue allows; runs the timeout. */
void sdo_process(uint32_t dt_us);
/* Abandons any transfer in progress (communication reset). */
void sdo_reset(void);

#endif
