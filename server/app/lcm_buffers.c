#include "lcm_buffers.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static long read_rmem_max(void)
{
    FILE *f = fopen("/proc/sys/net/core/rmem_max", "r");
    long v = -1;
    if (f) {
        if (fscanf(f, "%ld", &v) != 1)
            v = -1;
        fclose(f);
    }
    return v;
}

/* recv_buf_size=N from the URL's options, -1 when absent. */
static long url_recv_buf(const char *url)
{
    const char *q = url ? strchr(url, '?') : NULL;
    while (q) {
        q++;
        if (!strncmp(q, "recv_buf_size=", 14))
            return strtol(q + 14, NULL, 10);
        q = strchr(q, '&');
    }
    return -1;
}

void lcm_buffer_advice(const char *url, size_t pair_bytes, long rmem_max, char *msg, size_t len)
{
    msg[0] = '\0';
    if (url && *url && strncmp(url, "udpm://", 7) != 0)
        return; /* memq://, file://: no sockets */
    long need = (long)(2 * pair_bytes);
    if (rmem_max < 0)
        rmem_max = read_rmem_max();
    long asked = url_recv_buf(url);
    if (rmem_max >= 0 && rmem_max < need) {
        snprintf(msg, len,
                 "net.core.rmem_max is %ld bytes but a stereo pair is %zu: receivers on "
                 "this host lose fragments; as root: sysctl -w net.core.rmem_max=%ld, and put "
                 "recv_buf_size=%ld in the clients' LCM URL",
                 rmem_max, pair_bytes, need, need);
    } else if (asked >= 0 && asked < need) {
        snprintf(msg, len,
                 "recv_buf_size=%ld in the LCM URL is less than two stereo pairs (%ld bytes); "
                 "clients using this URL will lose fragments",
                 asked, need);
    }
}
