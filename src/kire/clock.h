/* kire/clock.h — a monotonic clock in seconds, for progress and timings. */
#ifndef KIRE_CLOCK_H
#define KIRE_CLOCK_H

#include "kire.h"

#ifdef __cplusplus
extern "C" {
#endif

double kire_clock_seconds(void);

#ifdef __cplusplus
}
#endif
#endif
