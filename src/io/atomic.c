/* atomic.c — temporary-file-then-move output, batches of outputs, and the
 * registry of temporaries a signal handler can remove. */
#define _GNU_SOURCE /* renameat2 */
#include "kire/io.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef RENAME_NOREPLACE
#define RENAME_NOREPLACE (1 << 0)
#endif

/* ---- the registry of temporaries (for kire_atomic_discard_all) ---- */

enum { SLOTS = 32, SLOT_FREE = 0, SLOT_CLAIMED = 1, SLOT_FILE = 2 };
static char g_slot_path[SLOTS][4096];
static volatile int g_slot_state[SLOTS];

/* Slots are numbered from 1: 0 (a zeroed kire_atomic_file) holds none. */
static int slot_claim(void)
{
    for (int i = 0; i < SLOTS; i++) {
        int expect = SLOT_FREE;
        if (__atomic_compare_exchange_n(&g_slot_state[i], &expect, SLOT_CLAIMED, 0, __ATOMIC_ACQ_REL, __ATOMIC_RELAXED))
            return i + 1;
    }
    return 0; /* more than SLOTS outputs at once: still written, only not removed by a signal */
}

static void slot_release(int *slot)
{
    if (*slot > 0) __atomic_store_n(&g_slot_state[*slot - 1], SLOT_FREE, __ATOMIC_RELEASE);
    *slot = 0;
}

void kire_atomic_discard_all(void)
{
    for (int i = 0; i < SLOTS; i++)
        if (__atomic_load_n(&g_slot_state[i], __ATOMIC_ACQUIRE) == SLOT_FILE) unlink(g_slot_path[i]);
}

/* ---- checks ---- */

static void split_dir(const char *path, char *dir, size_t cap, const char **base)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        snprintf(dir, cap, ".");
        *base = path;
    } else if (slash == path) {
        snprintf(dir, cap, "/");
        *base = slash + 1;
    } else {
        size_t n = (size_t)(slash - path);
        if (n >= cap) n = cap - 1;
        memcpy(dir, path, n);
        dir[n] = '\0';
        *base = slash + 1;
    }
}

/* An existing destination: only a regular file may be replaced, and only with overwrite. */
static kire_status check_existing(const char *path, int overwrite, kire_error *err)
{
    struct stat sb;
    if (lstat(path, &sb) != 0) return KIRE_OK;
    if (S_ISDIR(sb.st_mode)) return kire_error_set(err, KIRE_ERR_IO, "output %s is a folder; give a file name", path);
    if (S_ISLNK(sb.st_mode))
        return kire_error_set(err, KIRE_ERR_IO, "output %s is a symbolic link: Kire replaces only regular files; write to the real path", path);
    if (!S_ISREG(sb.st_mode))
        return kire_error_set(err, KIRE_ERR_IO, "output %s is a device or a pipe, not a regular file: give a file name", path);
    if (!overwrite) return kire_error_set(err, KIRE_ERR_EXISTS, "output %s already exists: use --force to overwrite it", path);
    return KIRE_OK;
}

kire_status kire_output_check(const char *path, int overwrite, kire_error *err)
{
    if (!path || !*path) return kire_error_set(err, KIRE_ERR_ARG, "no output path given");
    char dir[4096];
    const char *base;
    split_dir(path, dir, sizeof dir, &base);
    if (!*base) return kire_error_set(err, KIRE_ERR_ARG, "output %s names a folder; give a file name", path);
    struct stat sb;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return kire_error_set(err, KIRE_ERR_IO, "output folder %s does not exist: create it first", dir);
    if (access(dir, W_OK) != 0)
        return kire_error_set(err, KIRE_ERR_IO, "output folder %s is not writable: choose another output path", dir);
    return check_existing(path, overwrite, err);
}

/* ---- one file ---- */

kire_status kire_atomic_open(kire_atomic_file *af, const char *path, int overwrite, kire_error *err)
{
    memset(af, 0, sizeof *af);
    kire_status st = kire_output_check(path, overwrite, err);
    if (st) return st;
    if (strlen(path) + 32 >= sizeof af->tmp) return kire_error_set(err, KIRE_ERR_ARG, "output path is too long");
    char dir[4096];
    const char *base;
    split_dir(path, dir, sizeof dir, &base);
    snprintf(af->path, sizeof af->path, "%s", path);
    af->overwrite = overwrite;
    snprintf(af->tmp, sizeof af->tmp, "%.2000s/.%.1000s.kire-XXXXXX", dir, base);
    af->slot = slot_claim();
    int fd = mkstemp(af->tmp);
    if (fd < 0) {
        int e = errno;
        slot_release(&af->slot);
        af->tmp[0] = '\0';
        return kire_error_set(err, KIRE_ERR_IO, "cannot create a file in %s: %s", dir, strerror(e));
    }
    if (af->slot > 0) {
        memcpy(g_slot_path[af->slot - 1], af->tmp, sizeof af->tmp);
        __atomic_store_n(&g_slot_state[af->slot - 1], SLOT_FILE, __ATOMIC_RELEASE);
    }
    fchmod(fd, 0644);
    af->f = fdopen(fd, "wb");
    if (!af->f) {
        close(fd);
        kire_atomic_abort(af);
        return kire_error_set(err, KIRE_ERR_IO, "cannot write to %s: %s", dir, strerror(errno));
    }
    return KIRE_OK;
}

/* Moves tmp to path: without overwrite atomically refusing an existing path
 * (rename without replace, else a hard link); with it replacing only a
 * regular file. */
static kire_status place(const char *tmp, const char *path, int overwrite, kire_error *err)
{
    if (!overwrite) {
        if (renameat2(AT_FDCWD, tmp, AT_FDCWD, path, RENAME_NOREPLACE) == 0) return KIRE_OK;
        int e = errno;
        if (e != EINVAL && e != ENOSYS && e != ENOTSUP && e != EEXIST) goto io_error;
        if (e != EEXIST && link(tmp, path) == 0) { /* a file system without renameat2 */
            unlink(tmp);
            return KIRE_OK;
        }
        if (e == EEXIST || errno == EEXIST)
            return kire_error_set(err, KIRE_ERR_EXISTS, "output %s was created meanwhile (by another run?): use --force to overwrite it", path);
        kire_status st = check_existing(path, 0, err); /* neither: check, then rename */
        if (st) return st;
    } else {
        kire_status st = check_existing(path, 1, err);
        if (st) return st;
    }
    if (rename(tmp, path) == 0) return KIRE_OK;
io_error:
    return kire_error_set(err, KIRE_ERR_IO, "cannot create %s: %s", path, strerror(errno));
}

/* ---- batches ---- */

typedef struct staged {
    char tmp[4096], path[4096];
    int overwrite, slot;
} staged;

static _Thread_local int g_batch_depth;
static _Thread_local staged *g_batch;
static _Thread_local int g_batch_n, g_batch_cap;

void kire_output_batch_begin(void) { g_batch_depth++; }

static void batch_clear(void)
{
    for (int i = 0; i < g_batch_n; i++) {
        unlink(g_batch[i].tmp);
        slot_release(&g_batch[i].slot);
    }
    free(g_batch);
    g_batch = NULL;
    g_batch_n = g_batch_cap = 0;
}

/* An inner batch that failed spoils the outer one: its outputs are not placed either. */
static _Thread_local int g_batch_spoilt;

void kire_output_batch_abort(void)
{
    if (g_batch_depth > 0) g_batch_depth--;
    if (g_batch_depth > 0) g_batch_spoilt = 1;
    else {
        batch_clear();
        g_batch_spoilt = 0;
    }
}

kire_status kire_output_batch_commit(kire_error *err)
{
    if (g_batch_depth > 1) {
        g_batch_depth--;
        return KIRE_OK;
    }
    g_batch_depth = 0;
    if (g_batch_spoilt) {
        batch_clear();
        g_batch_spoilt = 0;
        return kire_error_set(err, KIRE_ERR_IO, "an output of this batch failed: none was written");
    }
    sigset_t hold, old;
    sigemptyset(&hold);
    sigaddset(&hold, SIGINT);
    sigaddset(&hold, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &hold, &old);
    kire_status st = KIRE_OK;
    int placed = 0;
    for (; placed < g_batch_n && !st; placed++)
        if ((st = place(g_batch[placed].tmp, g_batch[placed].path, g_batch[placed].overwrite, err))) break;
    if (st) /* all or none: take back the new files already placed */
        for (int i = 0; i < placed; i++)
            if (!g_batch[i].overwrite) unlink(g_batch[i].path);
    for (int i = 0; i < g_batch_n; i++)
        if (i < placed) g_batch[i].tmp[0] = '\0';
    for (int i = 0; i < g_batch_n; i++)
        if (g_batch[i].tmp[0]) unlink(g_batch[i].tmp);
    for (int i = 0; i < g_batch_n; i++) slot_release(&g_batch[i].slot);
    free(g_batch);
    g_batch = NULL;
    g_batch_n = g_batch_cap = 0;
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return st;
}

static kire_status batch_add(kire_atomic_file *af, kire_error *err)
{
    if (g_batch_n == g_batch_cap) {
        int cap = g_batch_cap ? 2 * g_batch_cap : 4;
        staged *b = realloc(g_batch, (size_t)cap * sizeof *b);
        if (!b) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        g_batch = b;
        g_batch_cap = cap;
    }
    staged *s = &g_batch[g_batch_n++];
    memcpy(s->tmp, af->tmp, sizeof s->tmp);
    memcpy(s->path, af->path, sizeof s->path);
    s->overwrite = af->overwrite;
    s->slot = af->slot; /* the batch now owns the temporary */
    af->slot = 0;
    af->tmp[0] = '\0';
    return KIRE_OK;
}

kire_status kire_atomic_commit(kire_atomic_file *af, kire_error *err)
{
    if (!af->tmp[0]) return kire_error_set(err, KIRE_ERR_ARG, "output file is not open");
    int bad = 0, e = 0;
    if (af->f) {
        bad = ferror(af->f);
        if (fflush(af->f) != 0) bad = 1;
        if (!bad && fsync(fileno(af->f)) != 0) bad = 1;
        e = errno;
        if (fclose(af->f) != 0) bad = 1;
        af->f = NULL;
    }
    if (bad) {
        kire_atomic_abort(af);
        return kire_error_set(err, KIRE_ERR_IO, "cannot write %s: %s", af->path, strerror(e ? e : EIO));
    }
    kire_status st = g_batch_depth > 0 ? batch_add(af, err) : place(af->tmp, af->path, af->overwrite, err);
    if (st) kire_atomic_abort(af);
    af->tmp[0] = '\0';
    slot_release(&af->slot);
    return st;
}

void kire_atomic_abort(kire_atomic_file *af)
{
    if (af->f) {
        fclose(af->f);
        af->f = NULL;
    }
    if (af->tmp[0]) {
        unlink(af->tmp);
        af->tmp[0] = '\0';
    }
    slot_release(&af->slot);
}
