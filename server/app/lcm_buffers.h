/* Socket-buffer advice for big frames over UDP multicast: LCM fragments a
 * stereo pair into ~64 KB datagrams that arrive back to back, and a receive
 * buffer smaller than about two pairs loses fragments (the whole pair then
 * never arrives). The kernel caps any request at net.core.rmem_max. */
#ifndef TARS_SERVER_LCM_BUFFERS_H
#define TARS_SERVER_LCM_BUFFERS_H

#include <stddef.h>

/* Writes a one-line warning into msg (empty when all is well) for a URL
 * carrying pairs of pair_bytes. rmem_max < 0: read /proc/sys/net/core/rmem_max. */
void lcm_buffer_advice(const char *url, size_t pair_bytes, long rmem_max, char *msg, size_t len);

#endif
