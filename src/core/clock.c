/* clock.c — the monotonic clock every stage and benchmark times itself with. */
#include "kire/clock.h"

#include <time.h>

double kire_clock_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}
