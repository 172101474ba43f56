/* Child processes for integration tests: start a built binary with its
 * stdout on a pipe, read lines with a deadline, stop it for sure. */
#ifndef TARS_TEST_PROC_UTIL_H
#define TARS_TEST_PROC_UTIL_H

#include <stddef.h>
#include <sys/types.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct test_proc {
    pid_t pid;
    int out_fd;     /* child's stdout, -1 if not captured */
    char buf[4096]; /* partial line storage */
    size_t len;
} test_proc_t;

#define TEST_PROC_STDOUT 1
#define TEST_PROC_MERGE_STDERR 2 /* with TEST_PROC_STDOUT: stderr into the same pipe */

/* argv[0] is the path. capture: 0 or TEST_PROC_STDOUT[|TEST_PROC_MERGE_STDERR]. envp NULL = inherit. Returns 0 or -errno. The child
 * dies with the test process (PR_SET_PDEATHSIG), so a crashed test leaves
 * nothing behind. */
int test_proc_start(test_proc_t *p, char *const argv[], char *const envp[], int capture);

/* Reads stdout until a line containing `needle` (copied to line), or the
 * deadline (0: one look at what has arrived, without waiting). 0, -ETIMEDOUT,
 * or -EPIPE when the child closed stdout. */
int test_proc_wait_line(test_proc_t *p, const char *needle, int timeout_ms, char *line,
                        size_t linelen);

/* Waits for exit up to timeout_ms: returns the exit status (>= 0), 128+sig
 * for a signal, or -ETIMEDOUT (child left running). */
int test_proc_wait(test_proc_t *p, int timeout_ms);

/* SIGTERM, then SIGKILL after grace_ms. Returns as test_proc_wait. */
int test_proc_stop(test_proc_t *p, int grace_ms);

/* Starts tars-puma-emu at `path` and reads its "pty /dev/pts/N" line into
 * pty. With `realtime` it runs SCHED_FIFO 50 through chrt when this process
 * may (the emulator stands for a controller with a CPU of its own, so a
 * state it is late with on a loaded machine is not blamed on the server
 * under test). 0, or -errno (-EPROTO: no pty line). */
int test_puma_emu_start(test_proc_t *p, const char *path, int realtime, char *pty, size_t len);

/* What the kernel dropped, so far, on the UDP sockets process `pid` has
 * bound to `port` whose receive buffer is at most max_rcvbuf bytes (as the
 * kernel reports it: twice what was asked), from ss(8)'s socket memory
 * report: an independent count of what a socket overflowed by. >= 0;
 * -ENOENT when no such socket is found. */
long test_proc_udp_drops(pid_t pid, int port, long max_rcvbuf);

#ifdef __cplusplus
}
#endif

#endif
