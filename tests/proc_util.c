#include "proc_util.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static long long mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int test_proc_start(test_proc_t *p, char *const argv[], char *const envp[], int capture)
{
    int fds[2] = {-1, -1};
    memset(p, 0, sizeof *p);
    p->out_fd = -1;
    if (capture && pipe2(fds, O_CLOEXEC) < 0)
        return -errno;
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0)
        return -errno;
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        if (capture) {
            dup2(fds[1], STDOUT_FILENO);
            if (capture & TEST_PROC_MERGE_STDERR)
                dup2(fds[1], STDERR_FILENO);
        }
        extern char **environ;
        execve(argv[0], argv, envp ? envp : environ);
        fprintf(stderr, "exec %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    p->pid = pid;
    if (capture) {
        close(fds[1]);
        p->out_fd = fds[0];
    }
    return 0;
}

int test_proc_wait_line(test_proc_t *p, const char *needle, int timeout_ms, char *line,
                        size_t linelen)
{
    long long deadline = mono_ms() + timeout_ms;
    int polled = 0; /* timeout 0: what has arrived, one look without waiting */
    for (;;) {
        char *nl;
        while ((nl = memchr(p->buf, '\n', p->len)) != NULL) {
            *nl = '\0';
            int hit = strstr(p->buf, needle) != NULL;
            if (hit && line)
                snprintf(line, linelen, "%s", p->buf);
            size_t used = (size_t)(nl - p->buf) + 1;
            memmove(p->buf, p->buf + used, p->len - used);
            p->len -= used;
            if (hit)
                return 0;
        }
        if (p->len == sizeof p->buf)
            p->len = 0; /* an over-long line: drop it */
        long long left = deadline - mono_ms();
        if (left <= 0 && (timeout_ms > 0 || polled))
            return -ETIMEDOUT;
        polled = 1;
        struct pollfd pfd = {.fd = p->out_fd, .events = POLLIN};
        int n = poll(&pfd, 1, left > 0 ? (int)left : 0);
        if (n < 0 && errno != EINTR)
            return -errno;
        if (n <= 0)
            continue;
        ssize_t r = read(p->out_fd, p->buf + p->len, sizeof p->buf - p->len);
        if (r == 0)
            return -EPIPE;
        if (r > 0)
            p->len += (size_t)r;
    }
}

int test_proc_wait(test_proc_t *p, int timeout_ms)
{
    long long deadline = mono_ms() + timeout_ms;
    if (p->pid <= 0)
        return -ECHILD;
    for (;;) {
        int status;
        pid_t r = waitpid(p->pid, &status, WNOHANG);
        if (r == p->pid) {
            p->pid = 0;
            if (p->out_fd >= 0)
                close(p->out_fd);
            p->out_fd = -1;
            return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        }
        if (mono_ms() >= deadline)
            return -ETIMEDOUT;
        struct timespec ts = {0, 5 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
}

int test_proc_stop(test_proc_t *p, int grace_ms)
{
    if (p->pid <= 0)
        return -ECHILD;
    kill(p->pid, SIGTERM);
    int rc = test_proc_wait(p, grace_ms);
    if (rc == -ETIMEDOUT) {
        kill(p->pid, SIGKILL);
        rc = test_proc_wait(p, 5000);
    }
    return rc;
}

int test_puma_emu_start(test_proc_t *p, const char *path, int realtime, char *pty, size_t len)
{
    char *rt[] = {"/usr/bin/chrt", "-f", "50", (char *)path, NULL};
    char **argv = realtime && system("chrt -f 50 true 2>/dev/null") == 0 ? rt : rt + 3;
    int rc = test_proc_start(p, argv, NULL, TEST_PROC_STDOUT);
    if (rc < 0)
        return rc;
    char line[256], name[128];
    rc = test_proc_wait_line(p, "pty ", 5000, line, sizeof line);
    if (rc < 0)
        return rc;
    if (sscanf(line, "pty %127s", name) != 1)
        return -EPROTO;
    snprintf(pty, len, "%s", name);
    return 0;
}

long test_proc_udp_drops(pid_t pid, int port, long max_rcvbuf)
{
    /* ss(8) (iproute2, beside ip(8)) pairs each socket with its owner and
     * its skmem: "users:((\"name\",pid=P,fd=F))" then "skmem:(r0,rbN,...,dM)". */
    FILE *f = popen("ss -u -a -m -n -p 2>/dev/null", "r");
    if (!f)
        return -errno;
    char line[1024], want_port[16], want_pid[32];
    snprintf(want_port, sizeof want_port, ":%d ", port);
    snprintf(want_pid, sizeof want_pid, "pid=%d,", (int)pid);
    long drops = 0;
    int mine = 0, sockets = 0;
    while (fgets(line, sizeof line, f)) {
        const char *sk = strstr(line, "skmem:(");
        if (!sk) {
            mine = strstr(line, want_port) && strstr(line, want_pid);
            continue;
        }
        const char *rb = strstr(sk, ",rb"), *d = strstr(sk, ",d");
        if (mine && rb && d && atol(rb + 3) <= max_rcvbuf) {
            drops += atol(d + 2);
            sockets++;
        }
        mine = 0;
    }
    int st = pclose(f);
    if (st != 0 && sockets == 0)
        return -ENOENT;
    return sockets ? drops : -ENOENT;
}
