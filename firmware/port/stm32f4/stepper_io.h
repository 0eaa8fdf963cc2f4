/* stepper_io.h -- STEP, DIR and enable outputs of the four drivers. */
#ifndef STEPPER_IO_H
#define STEPPER_IO_H

/* Ends the STEP pulses raised in the previous half tick. */
void stepper_io_lower_steps(void);

#endif
