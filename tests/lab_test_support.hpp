// Helpers for the C++ integration tests that run TARS binaries against each
// other over real LCM multicast (tests/run_all.sh puts each suite in a
// private network namespace): the URL of a test port, the built binaries,
// LCM's own tools, a scratch directory, and a child process that is always
// stopped. Header-only: each suite is its own executable.
#pragma once

#include <errno.h>
#include <stdlib.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "proc_util.h"

#include <check.h> // last: its macros clash with the C++ library

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

namespace labtest
{

// ttl=0 keeps every datagram on this host; 8 MB holds a burst of stereo
// pairs (.ci/run raises net.core.rmem_max to allow it).
inline std::string url(int port)
{
    return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0&recv_buf_size=8388608";
}

inline std::string bin(const char *name) { return std::string(TARS_BIN_DIR) + "/" + name; }

#ifdef TARS_LCM_BIN
// LCM's own tools: the pinned LCM 1.5.3's (make deps unpacks them beside
// the library we link; Debian's liblcm-bin is 1.3.1 and not a dependency).
inline std::string lcm_tool(const char *name) { return std::string(TARS_LCM_BIN) + "/" + name; }
#endif

// A fresh /tmp/tars-<what>-XXXXXX; the test fails if none can be made.
inline std::string make_tmpdir(const char *what)
{
    std::string tmpl = std::string("/tmp/tars-") + what + "-XXXXXX";
    char *d = mkdtemp(tmpl.data());
    ck_assert_msg(d != nullptr, "mkdtemp %s failed", tmpl.c_str());
    return d;
}

// A child process (argv[0] is its path); stopped when it goes out of scope.
struct Proc {
    test_proc_t p{};
    bool running = false;
    // capture: 0 or TEST_PROC_STDOUT[|TEST_PROC_MERGE_STDERR]; with `ready`
    // set, waits up to 20 s for a line containing it.
    explicit Proc(std::vector<std::string> args, int capture = 0, const char *ready = nullptr)
    {
        std::vector<char *> a;
        for (auto &s : args)
            a.push_back(s.data());
        a.push_back(nullptr);
        ck_assert_int_eq(test_proc_start(&p, a.data(), nullptr, capture), 0);
        running = true;
        if (ready) {
            char line[512];
            ck_assert_msg(test_proc_wait_line(&p, ready, 20000, line, sizeof line) == 0,
                          "%s did not say '%s'", args[0].c_str(), ready);
        }
    }
    Proc(const Proc &) = delete;
    Proc &operator=(const Proc &) = delete;
    int wait(int ms)
    {
        const int rc = test_proc_wait(&p, ms);
        running = rc == -ETIMEDOUT;
        return rc;
    }
    // Everything the child wrote to the captured pipe until it closed it.
    std::string drain()
    {
        std::string out(p.buf, p.len);
        char buf[4096];
        ssize_t n;
        while (p.out_fd >= 0 && (n = read(p.out_fd, buf, sizeof buf)) > 0)
            out.append(buf, static_cast<size_t>(n));
        return out;
    }
    ~Proc()
    {
        if (running)
            test_proc_stop(&p, 3000);
    }
};

} // namespace labtest
