/* switches.h -- home and limit switch inputs of the four axes. */
#ifndef SWITCHES_H
#define SWITCHES_H

/* Configures the inputs and their EXTI lines. */
void switches_init(void);

#endif
