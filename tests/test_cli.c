/* One set of command-line habits (docs/conventions.md, "Command lines"), held
 * for EVERY executable in build/bin, found by listing the directory, so a new
 * tool is checked the day it is built:
 *   -h and --help    exit 0, usage on stdout starting "usage: NAME" (the
 *                    name, not the path it was started by), nothing on stderr;
 *   an unknown flag  exit 2, the first stderr line starts "NAME: ";
 *   a missing value  (a flag that needs one, given last) exit 2, same prefix;
 *   a missing required argument (where a tool has one): exit 2, same prefix.
 * The binaries are started by their full path, as a user's shell or a
 * systemd unit does, which is what exposes argv[0] in messages. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <check.h>
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

#define MAX_ARGS 12
#define MAX_TOOLS 64

/* Per tool: a flag that takes a value (given without one), and the
 * arguments of a run that lacks a required one (NULL: the tool has no
 * required argument). A tool in build/bin missing from this table fails
 * the missing-value test: add it here when you add a binary. */
typedef struct tool_case {
    const char *name;
    const char *missing_value[MAX_ARGS];
    const char *missing_required[MAX_ARGS];
    int has_required;
} tool_case_t;

static const tool_case_t cases[] = {
    {"tars-server", {"--lcm"}, {""}, 1},
    {"tars-client", {"--headless", "--lcm"}, {"--headless"}, 1},
    {"tars-lab", {"--lcm"}, {0}, 0},
    {"tars-kin", {"fk", "--robot"}, {"fk"}, 1},
    {"tars-render", {"--camera"}, {""}, 1},
    {"tars-plan", {"send", "--key"}, {"send", "plan.yaml"}, 1},
    {"tars-keygen", {"--out"}, {""}, 1},
    {"tars-puma-emu", {"--start"}, {0}, 0},
    {"tars-master-emu", {"--fault"}, {0}, 0},
    {"tars-capture-probe", {"--left"}, {0}, 0},
    {"tars-status", {"--lcm"}, {0}, 0},
    {"tars-ctrl-host", {"--start"}, {0}, 0},
    /* Tools other issues add (DESIGN.md's command lines); checked when built. */
    {"tars-calib", {"stereo", "--left"}, {"stereo"}, 1},
    {"tars-latency", {"--lcm"}, {0}, 0},
    {"tars-netem", {"--in"}, {0}, 0},
    {"tars-point", {"--lcm"}, {"--pixel", "1,1"}, 1},
    {"tars-teleop", {"--key"}, {""}, 1},
};

typedef struct run {
    int status; /* exit code, 128+signal, or -1 when it had to be killed */
    char out[16384], err[16384];
} run_t;

static char tool_names[MAX_TOOLS][64];
static int num_tools;

static long long mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(a, b);
}

/* Every regular executable file in build/bin, sorted. */
static void list_tools(void)
{
    DIR *d = opendir(TARS_BIN_DIR);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d)) && num_tools < MAX_TOOLS) {
        char path[512];
        struct stat st;
        snprintf(path, sizeof path, "%s/%s", TARS_BIN_DIR, e->d_name);
        if (e->d_name[0] == '.' || stat(path, &st) || !S_ISREG(st.st_mode) || access(path, X_OK))
            continue;
        snprintf(tool_names[num_tools++], sizeof tool_names[0], "%.63s", e->d_name);
    }
    closedir(d);
    qsort(tool_names, (size_t)num_tools, sizeof tool_names[0], by_name);
}

static const tool_case_t *case_for(const char *name)
{
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        if (!strcmp(cases[i].name, name))
            return &cases[i];
    return NULL;
}

/* Runs build/bin/NAME with args (an empty first arg means none) in a
 * scratch HOME, stdin from /dev/null, both outputs captured; 10 s at most
 * (a tool that starts running instead of refusing is a failure). */
static void run_tool(const char *name, const char *const *args, run_t *r)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", TARS_BIN_DIR, name);
    char *argv[MAX_ARGS + 2] = {path};
    int n = 1;
    for (int i = 0; i < MAX_ARGS && args[i]; i++)
        if (args[i][0])
            argv[n++] = (char *)args[i];
    argv[n] = NULL;
    int po[2], pe[2];
    ck_assert_int_eq(pipe2(po, O_CLOEXEC), 0);
    ck_assert_int_eq(pipe2(pe, O_CLOEXEC), 0);
    char home[] = "/tmp/tars-cli-home-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(home));
    pid_t pid = fork();
    ck_assert_int_ge(pid, 0);
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        int null = open("/dev/null", O_RDONLY);
        dup2(null, STDIN_FILENO);
        dup2(po[1], STDOUT_FILENO);
        dup2(pe[1], STDERR_FILENO);
        setenv("HOME", home, 1);
        execv(path, argv);
        _exit(127);
    }
    close(po[1]);
    close(pe[1]);
    memset(r, 0, sizeof *r);
    size_t len[2] = {0, 0};
    char *buf[2] = {r->out, r->err};
    struct pollfd pfd[2] = {{.fd = po[0], .events = POLLIN}, {.fd = pe[0], .events = POLLIN}};
    long long deadline = mono_ms() + 30000; /* only a hung tool takes this long */
    int open_fds = 2, killed = 0;
    while (open_fds > 0) {
        long long left = deadline - mono_ms();
        if (left <= 0) {
            kill(pid, SIGKILL);
            killed = 1;
            break;
        }
        if (poll(pfd, 2, (int)left) < 0 && errno != EINTR)
            break;
        for (int i = 0; i < 2; i++) {
            if (pfd[i].fd < 0 || !pfd[i].revents)
                continue;
            char tmp[4096];
            ssize_t got = read(pfd[i].fd, tmp, sizeof tmp);
            if (got <= 0) {
                close(pfd[i].fd);
                pfd[i].fd = -1;
                open_fds--;
                continue;
            }
            size_t room = sizeof r->out - 1 - len[i];
            size_t take = (size_t)got < room ? (size_t)got : room;
            memcpy(buf[i] + len[i], tmp, take);
            len[i] += take;
        }
    }
    for (int i = 0; i < 2; i++)
        if (pfd[i].fd >= 0)
            close(pfd[i].fd);
    int st = 0;
    waitpid(pid, &st, 0);
    r->status = killed ? -1 : WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", home);
    if (system(cmd)) { /* a leftover scratch dir in /tmp is harmless */
    }
}

static void describe(const char *name, const char *const *args, char *out, size_t outlen)
{
    int n = snprintf(out, outlen, "%s", name);
    for (int i = 0; i < MAX_ARGS && args[i] && n < (int)outlen; i++)
        n += snprintf(out + n, outlen - (size_t)n, " %s", args[i][0] ? args[i] : "(no args)");
}

static void check_help(const char *name, const char *flag)
{
    const char *args[MAX_ARGS] = {flag};
    run_t r;
    char what[256];
    describe(name, args, what, sizeof what);
    run_tool(name, args, &r);
    ck_assert_msg(r.status == 0, "%s: exit %d, want 0; stderr: %.300s", what, r.status, r.err);
    char want[96];
    snprintf(want, sizeof want, "usage: %s", name);
    ck_assert_msg(!strncmp(r.out, want, strlen(want)) &&
                      (r.out[strlen(want)] == ' ' || r.out[strlen(want)] == '\n'),
                  "%s: stdout should start with '%s', starts with: %.120s", what, want, r.out);
    ck_assert_msg(r.err[0] == '\0', "%s: printed on stderr: %.300s", what, r.err);
}

static void check_usage_error(const char *name, const char *const *args)
{
    run_t r;
    char what[256];
    describe(name, args, what, sizeof what);
    run_tool(name, args, &r);
    ck_assert_msg(r.status == 2, "%s: exit %d, want 2 (usage error); stderr: %.300s", what,
                  r.status, r.err);
    char want[96];
    snprintf(want, sizeof want, "%s: ", name);
    ck_assert_msg(!strncmp(r.err, want, strlen(want)),
                  "%s: the first stderr line should start with '%s', it is: %.160s", what, want,
                  r.err);
    ck_assert_msg(!strstr(r.err, TARS_BIN_DIR), "%s: names the tool by its path: %.300s", what,
                  r.err);
}

/* Numbers a person mistypes are refused whole (exit 2, the flag named),
 * never read as their leading digits or as 0. */
static const struct {
    const char *name;
    const char *args[MAX_ARGS];
    const char *flag; /* the message names it */
} bad_numbers[] = {
    {"tars-plan", {"here", "--timeout", "two"}, "--timeout"},
    {"tars-plan", {"here", "--timeout", "0"}, "--timeout"},
    {"tars-plan", {"stop", "--count", "3x"}, "--count"},
    {"tars-plan", {"stop", "--count", "0"}, "--count"},
};

START_TEST(bad_numbers_exit_2)
{
    run_t r;
    char what[256];
    describe(bad_numbers[_i].name, bad_numbers[_i].args, what, sizeof what);
    check_usage_error(bad_numbers[_i].name, bad_numbers[_i].args);
    run_tool(bad_numbers[_i].name, bad_numbers[_i].args, &r);
    ck_assert_msg(strstr(r.err, bad_numbers[_i].flag), "%s: the message does not name %s: %.300s",
                  what, bad_numbers[_i].flag, r.err);
}
END_TEST

START_TEST(every_tool_is_found)
{
    /* The list is the test's input: if it came back short, every loop
     * below would pass without checking anything. */
    ck_assert_msg(num_tools >= 10, "found %d executables in %s, expected every TARS tool",
                  num_tools, TARS_BIN_DIR);
    ck_assert_ptr_nonnull(case_for("tars-server"));
    int server = 0;
    for (int i = 0; i < num_tools; i++)
        server |= !strcmp(tool_names[i], "tars-server");
    ck_assert_msg(server, "tars-server is not in %s", TARS_BIN_DIR);
}
END_TEST

START_TEST(short_help_exits_0)
{
    ck_assert_int_lt(_i, num_tools);
    check_help(tool_names[_i], "-h");
}
END_TEST

START_TEST(long_help_exits_0)
{
    ck_assert_int_lt(_i, num_tools);
    check_help(tool_names[_i], "--help");
}
END_TEST

START_TEST(unknown_flag_exits_2)
{
    ck_assert_int_lt(_i, num_tools);
    const char *name = tool_names[_i];
    const char *args[MAX_ARGS] = {"--bogus-flag"};
    check_usage_error(name, args);
}
END_TEST

START_TEST(missing_value_exits_2)
{
    ck_assert_int_lt(_i, num_tools);
    const char *name = tool_names[_i];
    const tool_case_t *tc = case_for(name);
    ck_assert_msg(tc,
                  "%s is in build/bin but not in tests/test_cli.c's table of cases: "
                  "add its missing-value and missing-required runs",
                  name);
    check_usage_error(name, tc->missing_value);
}
END_TEST

START_TEST(missing_required_exits_2)
{
    ck_assert_int_lt(_i, num_tools);
    const char *name = tool_names[_i];
    const tool_case_t *tc = case_for(name);
    ck_assert_msg(tc, "%s is not in tests/test_cli.c's table of cases", name);
    if (!tc->has_required)
        return; /* nothing it needs: it runs with defaults */
    check_usage_error(name, tc->missing_required);
}
END_TEST

/* Paths a new user types: tars-keygen --out ~/.tars/key without ~/.tars
 * (created 0700), tars-client --out A/B without A (created), and its
 * summary when nothing arrived ("nothing was rendered", not a 0.0 ms median). */
START_TEST(paths_are_created_and_empty_summaries_say_so)
{
    char dir[] = "/tmp/tars-cli-paths-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char key[256], out[256], cmd[600];
    snprintf(key, sizeof key, "%s/.tars/key", dir);
    const char *kargs[MAX_ARGS] = {"--out", key};
    run_t r;
    run_tool("tars-keygen", kargs, &r);
    ck_assert_msg(r.status == 0, "tars-keygen --out %s: exit %d: %s", key, r.status, r.err);
    struct stat st;
    snprintf(cmd, sizeof cmd, "%s/.tars", dir);
    ck_assert_int_eq(stat(cmd, &st), 0);
    ck_assert_int_eq(st.st_mode & 0777, 0700);
    ck_assert_int_eq(stat(key, &st), 0);
    ck_assert_int_eq(st.st_mode & 0777, 0600);

    snprintf(out, sizeof out, "%s/A/B", dir);
    const char *cargs[MAX_ARGS] = {"--headless",
                                   "--calib",
                                   TARS_LAB_CALIB,
                                   "--lcm",
                                   "udpm://239.255.76.67:7768?ttl=0&recv_buf_size=4194304",
                                   "--out",
                                   out,
                                   "--duration",
                                   "1"};
    run_tool("tars-client", cargs, &r);
    ck_assert_msg(r.status == 0, "tars-client: exit %d: %s", r.status, r.err);
    ck_assert_int_eq(stat(out, &st), 0);
    ck_assert(S_ISDIR(st.st_mode));
    ck_assert_msg(strstr(r.err, "received 0 pairs, rendered 0") &&
                      strstr(r.err, "nothing was rendered") && !strstr(r.err, "median"),
                  "%s", r.err);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) { /* leftover temp dir */
    }
}
END_TEST

int main(void)
{
    list_tools();
    Suite *s = suite_create("cli");
    TCase *tc = tcase_create("habits");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, every_tool_is_found);
    int n = num_tools > 0 ? num_tools : 1;
    tcase_add_loop_test(tc, short_help_exits_0, 0, n);
    tcase_add_loop_test(tc, long_help_exits_0, 0, n);
    tcase_add_loop_test(tc, unknown_flag_exits_2, 0, n);
    tcase_add_loop_test(tc, missing_value_exits_2, 0, n);
    tcase_add_loop_test(tc, missing_required_exits_2, 0, n);
    tcase_add_loop_test(tc, bad_numbers_exit_2, 0, (int)(sizeof bad_numbers / sizeof bad_numbers[0]));
    suite_add_tcase(s, tc);
    TCase *paths = tcase_create("paths");
    tcase_set_timeout(paths, 60);
    tcase_add_test(paths, paths_are_created_and_empty_summaries_say_so);
    suite_add_tcase(s, paths);
    return tars_check_run(s);
}
