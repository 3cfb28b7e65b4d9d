/* sim_internal.h - what the sim module's files share and nobody else
 * uses. */
#ifndef MM_SIM_INTERNAL_H
#define MM_SIM_INTERNAL_H

#include "sim.h"

#define SIM_PI 3.14159265358979323846

/* Strain bound and finiteness of the current state: 0 or SIM_FLAG_*. */
unsigned sim_check_state(const SimWorld *w, const SimParams *p);

#endif
