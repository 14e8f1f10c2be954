/* error.c — status strings, exit codes and message formatting. */
#include "kire/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *kire_status_str(kire_status s)
{
    switch (s) {
    case KIRE_OK: return "ok";
    case KIRE_ERR_ARG: return "invalid argument";
    case KIRE_ERR_NOMEM: return "out of memory";
    case KIRE_ERR_IO: return "file error";
    case KIRE_ERR_FORMAT: return "malformed input";
    case KIRE_ERR_MODEL: return "bad model file";
    case KIRE_ERR_UNSUPPORTED: return "unsupported input";
    case KIRE_ERR_NO_PERSON: return "no person found";
    case KIRE_ERR_INTERRUPTED: return "interrupted";
    case KIRE_ERR_BACKEND: return "library failure";
    case KIRE_ERR_EXISTS: return "output exists";
    default: return "unknown error";
    }
}

int kire_status_exit_code(kire_status s)
{
    switch (s) {
    case KIRE_OK: return 0;
    case KIRE_ERR_ARG: return 2;
    case KIRE_ERR_IO: return 3;
    case KIRE_ERR_FORMAT: return 4;
    case KIRE_ERR_UNSUPPORTED: return 4;
    case KIRE_ERR_MODEL: return 5;
    case KIRE_ERR_NO_PERSON: return 6;
    case KIRE_ERR_EXISTS: return 7;
    case KIRE_ERR_INTERRUPTED: return 130;
    case KIRE_ERR_NOMEM: return 8;
    case KIRE_ERR_BACKEND: return 9;
    default: return 1;
    }
}

kire_status kire_error_set(kire_error *err, kire_status code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        err->code = code;
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

kire_status kire_error_prefix(kire_error *err, const char *fmt, ...)
{
    if (!err) return KIRE_ERR_ARG;
    char prefix[KIRE_ERROR_MSG_MAX], old[KIRE_ERROR_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, err->msg, sizeof old);
    snprintf(err->msg, sizeof err->msg, "%.200s: %.300s", prefix, old);
    return err->code;
}

void kire_error_clear(kire_error *err)
{
    if (err) {
        err->code = KIRE_OK;
        err->msg[0] = '\0';
    }
}

const char *kire_version(void) { return KIRE_VERSION_STRING; }
