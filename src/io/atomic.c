/* atomic.c — temporary-file-then-rename output. */
#include "kire/io.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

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
    if (stat(path, &sb) == 0) {
        if (S_ISDIR(sb.st_mode)) return kire_error_set(err, KIRE_ERR_IO, "output %s is a folder; give a file name", path);
        if (!overwrite)
            return kire_error_set(err, KIRE_ERR_EXISTS, "output %s already exists: use --force to overwrite it", path);
    }
    return KIRE_OK;
}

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
    snprintf(af->tmp, sizeof af->tmp, "%.2000s/.%.1000s.kire-XXXXXX", dir, base);
    int fd = mkstemp(af->tmp);
    if (fd < 0) {
        af->tmp[0] = '\0';
        return kire_error_set(err, KIRE_ERR_IO, "cannot create a file in %s: %s", dir, strerror(errno));
    }
    fchmod(fd, 0644);
    af->f = fdopen(fd, "wb");
    if (!af->f) {
        close(fd);
        unlink(af->tmp);
        af->tmp[0] = '\0';
        return kire_error_set(err, KIRE_ERR_IO, "cannot write to %s: %s", dir, strerror(errno));
    }
    return KIRE_OK;
}

kire_status kire_atomic_commit(kire_atomic_file *af, kire_error *err)
{
    if (!af->f) return kire_error_set(err, KIRE_ERR_ARG, "output file is not open");
    int bad = ferror(af->f);
    if (fflush(af->f) != 0) bad = 1;
    if (!bad && fsync(fileno(af->f)) != 0) bad = 1;
    int e = errno;
    if (fclose(af->f) != 0) bad = 1;
    af->f = NULL;
    if (bad) {
        unlink(af->tmp);
        af->tmp[0] = '\0';
        return kire_error_set(err, KIRE_ERR_IO, "cannot write %s: %s (disk full?)", af->path, strerror(e ? e : EIO));
    }
    if (rename(af->tmp, af->path) != 0) {
        e = errno;
        unlink(af->tmp);
        af->tmp[0] = '\0';
        return kire_error_set(err, KIRE_ERR_IO, "cannot create %s: %s", af->path, strerror(e));
    }
    af->tmp[0] = '\0';
    return KIRE_OK;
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
}
