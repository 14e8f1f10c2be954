/*
 * kire/error.h — internal: filling the error record (kire.h, "Errors").
 */
#ifndef KIRE_ERROR_H
#define KIRE_ERROR_H

#include "kire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Prefix an existing message: "<prefix>: <old message>". Returns err->code. */
kire_status kire_error_prefix(kire_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#ifdef __cplusplus
}
#endif
#endif
