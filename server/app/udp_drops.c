/* Kernel receive-buffer drops of this process's UDP sockets, for
 * TARS_STATUS (publish.h). LCM's receiving socket is inside the library, so
 * it is found the way `ss` finds sockets: the inodes behind /proc/self/fd,
 * matched with the lines of /proc/net/udp{,6}, whose last column counts the
 * datagrams dropped because the socket's receive buffer was full. */
#include "publish.h"

#include <dirent.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAX_SOCKETS 64

static int self_socket_inodes(unsigned long *inodes, int max)
{
    DIR *d = opendir("/proc/self/fd");
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && n < max) {
        char target[64];
        ssize_t len = readlinkat(dirfd(d), e->d_name, target, sizeof target - 1);
        if (len <= 0)
            continue;
        target[len] = '\0';
        unsigned long ino;
        if (sscanf(target, "socket:[%lu]", &ino) == 1)
            inodes[n++] = ino;
    }
    closedir(d);
    return n;
}

static int64_t drops_in(const char *table, const unsigned long *inodes, int n)
{
    FILE *f = fopen(table, "r");
    if (!f)
        return -1;
    char line[512];
    int64_t sum = 0;
    if (!fgets(line, sizeof line, f)) { /* header */
        fclose(f);
        return 0;
    }
    while (fgets(line, sizeof line, f)) {
        /* sl local rem st tx:rx tr:when retrnsmt uid timeout inode ref ptr drops */
        unsigned long ino = 0;
        unsigned long long drops = 0;
        if (sscanf(line, "%*s %*s %*s %*s %*s %*s %*s %*s %*s %lu %*s %*s %llu", &ino, &drops) != 2)
            continue;
        for (int i = 0; i < n; i++)
            if (inodes[i] == ino)
                sum += (int64_t)drops;
    }
    fclose(f);
    return sum;
}

int64_t udp_drops_self(void)
{
    unsigned long inodes[MAX_SOCKETS];
    int n = self_socket_inodes(inodes, MAX_SOCKETS);
    if (n < 0)
        return -1;
    int64_t a = drops_in("/proc/net/udp", inodes, n), b = drops_in("/proc/net/udp6", inodes, n);
    if (a < 0 && b < 0)
        return -1;
    return (a > 0 ? a : 0) + (b > 0 ? b : 0);
}
