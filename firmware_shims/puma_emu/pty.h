/* Pseudo-terminal plumbing of the controller emulator: the master side is
 * the "controller end" of the serial cable, the slave is the device node the
 * host opens as if it were /dev/ttyUSB0. */
#ifndef PUMA_PTY_H
#define PUMA_PTY_H

#include <stdbool.h>
#include <stddef.h>

/* Opens a non-blocking master, unlocks the slave and makes it raw 115200
 * 8N1. Returns the master fd or -errno; on error *what names the failing
 * call. The slave path is written to slave[cap]. */
int pty_open(char *slave, size_t cap, const char **what);

/* Re-applies raw 115200 8N1 to the slave through the master (Linux applies
 * termios ioctls on a master to its slave). 0 or -errno. */
int pty_make_raw(int master);

/* True while some process holds the slave open. With none, Linux reports
 * POLLHUP on the master permanently and read() fails with EIO, so the
 * emulator must stop polling it and probe instead. */
bool pty_peer_present(int master);

#endif
