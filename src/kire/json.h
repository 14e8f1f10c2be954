/*
 * kire/json.h — a small, strict JSON reader (RFC 8259) into a tree, with a
 * nesting limit, used for landmark files, settings and test expectations.
 */
#ifndef KIRE_JSON_H
#define KIRE_JSON_H

#include "kire.h"

#include <stddef.h>
#include <stdio.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kire_json_type {
    KIRE_JSON_NULL, KIRE_JSON_BOOL, KIRE_JSON_NUMBER, KIRE_JSON_STRING, KIRE_JSON_ARRAY, KIRE_JSON_OBJECT
} kire_json_type;

typedef struct kire_json {
    kire_json_type type;
    double number;            /* NUMBER, BOOL (0/1) */
    char *string;             /* STRING (NUL-terminated, may contain NUL escapes cut) */
    char *key;                /* member name when inside an object */
    size_t n;                 /* ARRAY/OBJECT: number of children */
    struct kire_json *child;  /* ARRAY/OBJECT: array of n children */
} kire_json;

/* Parses text[0..len). Errors give the line and column. */
kire_status kire_json_parse(const char *text, size_t len, kire_json **out, kire_error *err);
kire_status kire_json_load(const char *path, kire_json **out, kire_error *err);
void kire_json_free(kire_json *j);

/* Member of an object by name, or NULL. */
const kire_json *kire_json_get(const kire_json *obj, const char *key);
/* i-th element of an array, or NULL. */
const kire_json *kire_json_at(const kire_json *arr, size_t i);
/* Writes s to f as a JSON string (kire_json_quote's escapes). */
void kire_json_write_string(FILE *f, const char *s);

/* Number value, or dflt when j is not a number. */
double kire_json_num(const kire_json *j, double dflt);

#ifdef __cplusplus
}
#endif
#endif
