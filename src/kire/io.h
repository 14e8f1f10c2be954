/*
 * kire/io.h — atomic output files: every output is written to a temporary
 * file in the destination folder and moved into place only when complete,
 * so a failure or interruption never leaves a half-written file.
 *
 * Rules every output follows:
 * - an existing output is refused unless overwrite is set, and the refusal
 *   is atomic: the final step links the file into place without replacing
 *   (two runs writing the same new path: exactly one succeeds);
 * - only regular files are replaced: a symlink, a device, a FIFO or a
 *   folder at the output path is refused even with overwrite;
 * - outputs committed while a batch is open (kire_output_batch_begin) are
 *   moved into place together when the batch commits, or none of them.
 */
#ifndef KIRE_IO_H
#define KIRE_IO_H

#include "kire.h"

#include <stdio.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kire_atomic_file {
    FILE *f;          /* the temporary, open for writing; NULL once closed */
    char tmp[4096];   /* the temporary's path, "" when there is none */
    char path[4096];  /* the destination */
    int overwrite;
    int slot;         /* in the registry of temporaries (kire_atomic_discard_all): 1 + index, 0 none */
} kire_atomic_file;

/* Checks the destination (folder exists and is writable; an existing file
 * is refused unless overwrite, anything but a regular file always) and
 * opens the temporary file. */
kire_status kire_atomic_open(kire_atomic_file *af, const char *path, int overwrite, kire_error *err);
/* Flushes, syncs, closes (when af->f is still open: a writer with its own
 * I/O may close the temporary itself) and moves it into place, or, while a
 * batch is open, hands it to the batch. On failure the temporary is removed. */
kire_status kire_atomic_commit(kire_atomic_file *af, kire_error *err);
/* Removes the temporary file; safe to call twice or after commit. */
void kire_atomic_abort(kire_atomic_file *af);

/* Reads a whole input file into *data (NUL-terminated, free() it), *len
 * bytes. Refused with a one-line message naming what (e.g. "BVH"): a
 * folder, a pipe or a device (nothing is read from them), an empty file,
 * one larger than max_bytes (before reading it). */
kire_status kire_file_read(const char *path, size_t max_bytes, const char *what, char **data, size_t *len, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
