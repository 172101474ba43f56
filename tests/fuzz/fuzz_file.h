/* For the fuzz targets of file loaders (make fuzz): the loaders take a path,
 * so each input is written into one memfd, reached as /proc/self/fd/N. No
 * file on disk, nothing left behind, and the loader opens it exactly as it
 * opens a user's file. Header-only, C and C++. */
#ifndef TARS_FUZZ_FILE_H
#define TARS_FUZZ_FILE_H

#define _GNU_SOURCE 1
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

/* The path of a file holding exactly data[len]; abort() if the memfd cannot
 * be made (not an input's fault, so the run stops). */
static inline const char *fuzz_file(const uint8_t *data, size_t len)
{
    static int fd = -1;
    static char path[64];
    if (fd < 0) {
        fd = memfd_create("tars-fuzz", 0);
        if (fd < 0)
            abort();
        snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
    }
    if (ftruncate(fd, 0) != 0 || (len && pwrite(fd, data, len, 0) != (ssize_t)len))
        abort();
    return path;
}

#endif
