/* bytes.h — reading little-endian binary files from memory with every read
 * checked against the bytes left (VMD, PMX, PMD). Internal to src/io. */
#ifndef KIRE_IO_BYTES_H
#define KIRE_IO_BYTES_H

#include <stdint.h>
#include <string.h>

#include "kire/error.h"

typedef struct kire_bytes {
    const unsigned char *p;
    size_t n, off;
    const char *name;   /* the file, for messages */
    const char *kind;   /* what it should be, for messages: "VMD file", "MMD model" */
    kire_error *err;
} kire_bytes;

/* KIRE_OK if k more bytes are there, else "truncated at byte N (what)". */
static inline kire_status kire_bytes_need(kire_bytes *r, size_t k, const char *what)
{
    if (k > r->n - r->off)
        return kire_error_set(r->err, KIRE_ERR_FORMAT, "%s: truncated at byte %zu (%s): not a complete %s", r->name, r->off,
                              what, r->kind);
    return KIRE_OK;
}

/* Unchecked reads: call kire_bytes_need first. */
static inline uint32_t kire_bytes_u32(kire_bytes *r)
{
    const unsigned char *b = r->p + r->off;
    r->off += 4;
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static inline uint16_t kire_bytes_u16(kire_bytes *r)
{
    const unsigned char *b = r->p + r->off;
    r->off += 2;
    return (uint16_t)(b[0] | b[1] << 8);
}

static inline float kire_bytes_f32(kire_bytes *r)
{
    uint32_t u = kire_bytes_u32(r);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* A u32 count, checked against the bytes left for records of at least rec bytes each. */
static inline kire_status kire_bytes_count(kire_bytes *r, size_t rec, const char *what, uint32_t *c)
{
    kire_status st = kire_bytes_need(r, 4, what);
    if (st) return st;
    *c = kire_bytes_u32(r);
    if ((uint64_t)*c * rec > r->n - r->off)
        return kire_error_set(r->err, KIRE_ERR_FORMAT, "%s: %u %s promised but the file ends first: truncated or corrupt",
                              r->name, *c, what);
    return KIRE_OK;
}

#endif
