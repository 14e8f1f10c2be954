/* file.c — reading a whole input file, the one way every reader does it. */
#include "kire/io.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

kire_status kire_file_read(const char *path, size_t max_bytes, const char *what, char **data, size_t *len, kire_error *err)
{
    *data = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC); /* O_NONBLOCK: a FIFO with no writer must not hang */
    if (fd < 0) return kire_error_set(err, KIRE_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    struct stat sb;
    kire_status st = KIRE_OK;
    if (fstat(fd, &sb) != 0) {
        st = kire_error_set(err, KIRE_ERR_IO, "cannot read %s: %s", path, strerror(errno));
    } else if (S_ISDIR(sb.st_mode)) {
        st = kire_error_set(err, KIRE_ERR_IO, "%s is a folder: give a %s file", path, what);
    } else if (!S_ISREG(sb.st_mode)) {
        st = kire_error_set(err, KIRE_ERR_IO, "%s is a pipe or a device, not a file: save the %s to a file first", path, what);
    } else if (sb.st_size == 0) {
        st = kire_error_set(err, KIRE_ERR_FORMAT, "%s is empty (0 bytes): give a %s file", path, what);
    } else if ((unsigned long long)sb.st_size > max_bytes) {
        st = kire_error_set(err, KIRE_ERR_UNSUPPORTED, "%s is %.0f MiB, more than a %s file Kire reads (%.0f MiB)", path,
                            (double)sb.st_size / 1048576.0, what, (double)max_bytes / 1048576.0);
    }
    if (st) {
        close(fd);
        return st;
    }
    size_t want = (size_t)sb.st_size;
    char *buf = malloc(want + 1);
    if (!buf) {
        close(fd);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory reading %s (%.0f MiB)", path, (double)want / 1048576.0);
    }
    size_t n = 0;
    while (n < want) { /* the size stat gave: a file growing meanwhile is read as it was */
        ssize_t r = read(fd, buf + n, want - n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        n += (size_t)r;
    }
    int e = errno;
    close(fd);
    if (n < want) {
        free(buf);
        return kire_error_set(err, KIRE_ERR_IO, "cannot read %s: %s", path, n ? "it shrank while being read" : strerror(e));
    }
    buf[n] = '\0';
    *data = buf;
    *len = n;
    return KIRE_OK;
}
