/* Paths that name something other than a regular file, for the loader
 * suites (C and C++): a FIFO with no writer (open(2) of it blocks), a
 * directory, and a character device. Each loader must refuse all three at
 * once, naming the file (proto/base/tars_file.h); a hang fails the test by
 * Check's timeout. */
#ifndef TARS_TEST_NOT_REGULAR_H
#define TARS_TEST_NOT_REGULAR_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef struct {
    char path[3][256];
    const char *what[3]; /* the words the refusal must contain */
} not_regular_t;

/* 0, or -1 if the scratch directory or FIFO cannot be made. */
static inline int not_regular_make(not_regular_t *n)
{
    char dir[] = "/tmp/tars-notreg-XXXXXX";
    if (!mkdtemp(dir))
        return -1;
    snprintf(n->path[0], sizeof n->path[0], "%s/fifo.yaml", dir);
    if (mkfifo(n->path[0], 0600) < 0)
        return -1;
    snprintf(n->path[1], sizeof n->path[1], "%s", dir);
    snprintf(n->path[2], sizeof n->path[2], "/dev/null");
    n->what[0] = "a FIFO, not a regular file";
    n->what[1] = "a directory, not a regular file";
    n->what[2] = "a device, not a regular file";
    return 0;
}

static inline void not_regular_remove(const not_regular_t *n)
{
    remove(n->path[0]);
    remove(n->path[1]);
}

#endif
