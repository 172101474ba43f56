/* Opening a file a user named on a command line or in a config, for
 * reading. A FIFO, a tty or a directory named by mistake must not hang the
 * loader (open(2) of a FIFO waits for a writer; a read of a tty waits for a
 * line): the file is opened non-blocking, refused unless it is a regular
 * file, and only then switched back to blocking reads. Header-only (C and
 * C++), like tars_time.h; every loader of TARS goes through it
 * (docs/conventions.md, "Files"). */
#ifndef TARS_FILE_H
#define TARS_FILE_H

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A read-only descriptor of the regular file at path; or -errno with *why
 * the reason ("No such file or directory", "a FIFO, not a regular file"). */
static inline int tars_open_regular(const char *path, const char **why)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        int e = errno;
        *why = strerror(e);
        return -e;
    }
    struct stat st;
    if (fstat(fd, &st) < 0) {
        int e = errno;
        close(fd);
        *why = strerror(e);
        return -e;
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        *why = S_ISDIR(st.st_mode)    ? "a directory, not a regular file"
               : S_ISFIFO(st.st_mode) ? "a FIFO, not a regular file"
               : S_ISSOCK(st.st_mode) ? "a socket, not a regular file"
                                      : "a device, not a regular file";
        return -EINVAL;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) < 0) {
        int e = errno;
        close(fd);
        *why = strerror(e);
        return -e;
    }
    return fd;
}

/* The same as a stdio stream ("r"); NULL with errno set and *why. */
static inline FILE *tars_fopen_regular(const char *path, const char **why)
{
    int fd = tars_open_regular(path, why);
    if (fd < 0) {
        errno = -fd;
        return NULL;
    }
    FILE *f = fdopen(fd, "r");
    if (!f) {
        int e = errno;
        close(fd);
        *why = strerror(e);
        errno = e;
    }
    return f;
}

#endif
