/*
 * kire/io.h — atomic output files: every output is written to a temporary
 * file in the destination folder and renamed into place only when complete,
 * so a failure or interruption never leaves a half-written file.
 */
#ifndef KIRE_IO_H
#define KIRE_IO_H

#include <stdio.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kire_atomic_file {
    FILE *f;
    char tmp[4096];
    char path[4096];
} kire_atomic_file;

/* Checks the destination (folder exists and is writable; an existing file
 * is refused unless overwrite) and opens the temporary file. */
kire_status kire_atomic_open(kire_atomic_file *af, const char *path, int overwrite, kire_error *err);
/* Flushes, syncs and renames into place. On failure the temporary is removed. */
kire_status kire_atomic_commit(kire_atomic_file *af, kire_error *err);
/* Removes the temporary file; safe to call twice or after commit. */
void kire_atomic_abort(kire_atomic_file *af);
/* Checks only (no file created): the same rules as kire_atomic_open. */
kire_status kire_output_check(const char *path, int overwrite, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
