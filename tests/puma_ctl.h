/* The bench side of tars-puma-emu for test suites: its --control socket
 * (one command per line, one "ok ..." / "error: ..." line back; the
 * commands are in docs/serial_protocol.md). Failures are Check assertions. */
#ifndef TARS_TEST_PUMA_CTL_H
#define TARS_TEST_PUMA_CTL_H

#include <stddef.h>

/* Connects to the socket at path; returns the fd. */
int puma_ctl_connect(const char *path);
/* Sends cmd, asserts the reply starts with "ok"; the reply line (without
 * the newline) goes to reply[cap] when reply is not NULL. */
void puma_ctl(int fd, const char *cmd, char *reply, size_t cap);
/* A counter of the "stats" reply, e.g. "setpoints_applied". */
long long puma_ctl_stat(int fd, const char *key);
/* The arm's true joint angles ("pose"), rad. */
void puma_ctl_pose(int fd, double q[6]);

#endif
