/*
 * kire/error.h — error codes and the error record every library call fills.
 *
 * The library never prints and never exits: each fallible function returns a
 * kire_status and, when given a non-NULL kire_error, writes a one-line message
 * into it that names the problem and, where possible, what to do about it.
 * The CLI maps the status to an exit code (see kire_status_exit_code()).
 */
#ifndef KIRE_ERROR_H
#define KIRE_ERROR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kire_status {
    KIRE_OK = 0,
    KIRE_ERR_ARG,          /* bad argument or option value */
    KIRE_ERR_NOMEM,        /* out of memory */
    KIRE_ERR_IO,           /* file missing, unreadable or unwritable */
    KIRE_ERR_FORMAT,       /* input file is malformed or not the format expected */
    KIRE_ERR_MODEL,        /* model file corrupt or inconsistent */
    KIRE_ERR_UNSUPPORTED,  /* valid input using a feature Kire does not handle */
    KIRE_ERR_NO_PERSON,    /* no person found in the input */
    KIRE_ERR_INTERRUPTED,  /* cancelled by the caller (e.g. SIGINT) */
    KIRE_ERR_BACKEND,      /* a third-party library failed */
    KIRE_ERR_EXISTS,       /* output exists and overwriting was not allowed */
    KIRE_STATUS_COUNT
} kire_status;

#define KIRE_ERROR_MSG_MAX 512

typedef struct kire_error {
    kire_status code;
    char msg[KIRE_ERROR_MSG_MAX];
} kire_error;

/* Short fixed description of a status ("malformed input", ...). */
const char *kire_status_str(kire_status s);

/* Process exit code the CLI uses for a status (documented in README). */
int kire_status_exit_code(kire_status s);

/* Fill err (if non-NULL) with code and a printf-style message; returns code. */
kire_status kire_error_set(kire_error *err, kire_status code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prefix an existing message: "<prefix>: <old message>". Returns err->code. */
kire_status kire_error_prefix(kire_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

void kire_error_clear(kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
