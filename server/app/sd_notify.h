/* systemd's service notification, by hand (the NOTIFY_SOCKET datagram
 * protocol of sd_notify(3)), so tars-server needs no libsystemd: READY=1
 * when its devices are open, WATCHDOG=1 from the main loop, STOPPING=1.
 * Outside systemd (no NOTIFY_SOCKET) every call is a no-op returning 0. */
#ifndef TARS_SERVER_SD_NOTIFY_H
#define TARS_SERVER_SD_NOTIFY_H

#include <stdint.h>

/* Sends state ("READY=1", ...) to $NOTIFY_SOCKET. 0 or -errno. */
int sd_notify_send(const char *state);

/* $WATCHDOG_USEC when the watchdog is meant for this process
 * ($WATCHDOG_PID unset or ours), else 0. */
int64_t sd_watchdog_usec(void);

#endif
