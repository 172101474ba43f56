// The control lease as the server publishes it (TARS_STATUS lease_holder,
// lease_age_us, lease_expires_us), end to end over real multicast with two
// senders: tars-lab --key (the real tars-server on the emulated controller
// and cameras), `tars-plan send --sender alice` running a plan, then
// `--sender bob` refused with LEASE_HELD. What a person sees must name the
// real holder at each step: the statuses themselves (alice, held while her
// plan is active; then lapsing; then free), `tars-status --once --json` and
// its page, and the operator session that feeds the window's HUD (a
// headless `tars-client --script --sender carol`, which logs the HUD's lease
// text once per holder and calls alice "another client"). No time is asserted: the test
// waits for each state, with generous limits.
#include <lcm/lcm-cpp.hpp>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "proc_util.h"
#include "tars/joint_state_t.hpp"
#include "tars/server_status_t.hpp"

#include <check.h> // last: its macros clash with the C++ library
#include "check_main.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_LAB_CALIB)
#error "TARS_BIN_DIR (build/bin) and TARS_LAB_CALIB (firmware_shims/lab) must be defined"
#endif

namespace
{

const std::string kUrl = "udpm://239.255.76.67:7871?ttl=0&recv_buf_size=4194304";

std::string bin(const char *name)
{
    return std::string(TARS_BIN_DIR) + "/" + name;
}

int64_t mono_ms()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

struct Proc {
    test_proc_t p{};
    bool running = false;
    explicit Proc(std::vector<std::string> args,
                  int capture = TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR)
    {
        std::vector<char *> a;
        for (auto &s : args)
            a.push_back(s.data());
        a.push_back(nullptr);
        ck_assert_int_eq(test_proc_start(&p, a.data(), nullptr, capture), 0);
        running = true;
    }
    bool wait_line(const char *what, int ms, std::string *line = nullptr)
    {
        static char buf[16384];
        const bool ok = test_proc_wait_line(&p, what, ms, buf, sizeof buf) == 0;
        if (ok && line)
            *line = buf;
        return ok;
    }
    int wait(int ms)
    {
        const int rc = test_proc_wait(&p, ms);
        running = rc == -ETIMEDOUT;
        return rc;
    }
    // Every line the child writes until it closes its output.
    std::string read_all(int ms)
    {
        std::string out, line;
        while (wait_line("", ms, &line))
            out += line + "\n";
        return out;
    }
    ~Proc()
    {
        if (running)
            test_proc_stop(&p, 3000);
    }
};

// Every TARS_STATUS's lease, in order, and the latest measured joints.
struct Lease {
    std::string holder;
    int64_t age_us, expires_us;
};

struct Bus {
    lcm::LCM lcm{kUrl};
    std::vector<Lease> seen;
    std::vector<double> q;
    Bus()
    {
        ck_assert_msg(lcm.good(), "LCM %s (multicast route? run via tests/run_all.sh)",
                      kUrl.c_str());
        lcm.subscribe("TARS_STATUS", &Bus::on_status, this);
        lcm.subscribe("TARS_JOINT_STATE", &Bus::on_joints, this);
    }
    void on_status(const lcm::ReceiveBuffer *, const std::string &, const tars::server_status_t *m)
    {
        seen.push_back({m->lease_holder, m->lease_age_us, m->lease_expires_us});
    }
    void on_joints(const lcm::ReceiveBuffer *, const std::string &, const tars::joint_state_t *m)
    {
        q = m->q;
    }
    void pump(int ms)
    {
        const int64_t end = mono_ms() + ms;
        for (int64_t now = mono_ms(); now < end; now = mono_ms())
            lcm.handleTimeout(static_cast<int>(end - now));
    }
    // Pumps until a status after index `from` satisfies pred; its index or -1.
    template <class P> long wait_for(size_t from, int ms, P pred)
    {
        const int64_t end = mono_ms() + ms;
        size_t i = from;
        while (mono_ms() < end) {
            lcm.handleTimeout(100);
            for (; i < seen.size(); i++)
                if (pred(seen[i]))
                    return static_cast<long>(i);
        }
        return -1;
    }
};

// Runs tars-status with args to the end: exit code, output in *out.
int run_status(std::vector<std::string> args, std::string *out)
{
    args.insert(args.begin(), {bin("tars-status"), "--lcm", kUrl});
    Proc p(args);
    out->clear();
    std::string line;
    while (p.wait_line("", 20000, &line)) // every line until it closes stdout
        *out += line + "\n";
    return p.wait(10000);
}

std::string make_tmpdir()
{
    char tmpl[] = "/tmp/tars-lease-XXXXXX";
    char *d = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(d);
    return d;
}

} // namespace

START_TEST(two_senders_see_the_real_holder)
{
    const std::string dir = make_tmpdir(), key = dir + "/key";
    {
        Proc kg({bin("tars-keygen"), "--out", key});
        ck_assert_int_eq(kg.wait(10000), 0);
    }
    // Small frames: the lease is the point here, not the video.
    Proc lab({bin("tars-lab"), "--lcm", kUrl, "--key", key, "--width", "320", "--height", "240",
              "--fps", "15"},
             TEST_PROC_STDOUT);
    ck_assert_msg(lab.wait_line("ready", 30000), "tars-lab did not become ready");
    Bus bus;
    bus.pump(1000);
    ck_assert_msg(bus.q.size() == 6, "no TARS_JOINT_STATE on %s", kUrl.c_str());
    ck_assert_msg(!bus.seen.empty(), "no TARS_STATUS on %s", kUrl.c_str());
    ck_assert_str_eq(bus.seen.back().holder.c_str(), "");
    ck_assert_int_eq(bus.seen.back().expires_us, 0);

    // The operator session (the HUD's feed), as carol, watching.
    {
        std::ofstream s(dir + "/watch.script");
        s << "# carol only watches the lease\n60.0 quit\n";
    }
    Proc carol({bin("tars-client"), "--headless", "--lcm", kUrl, "--calib", TARS_LAB_CALIB, "--key",
                key, "--sender", "carol", "--script", dir + "/watch.script", "--out",
                dir + "/carol", "--every", "100000", "--no-hud", "--no-stamps"});

    // A 4 s plan from where the arm is: alice takes the lease.
    std::vector<double> to = bus.q;
    to[0] += 0.3;
    {
        std::ofstream f(dir + "/a.yaml");
        char b[512];
        f << "robot: puma560\nplan_id: 21\nwaypoints:\n";
        const std::vector<double> *q[2] = {&bus.q, &to};
        for (int k = 0; k < 2; k++) {
            std::snprintf(b, sizeof b, "  - {q: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f], t: %.1f}\n",
                          (*q[k])[0], (*q[k])[1], (*q[k])[2], (*q[k])[3], (*q[k])[4], (*q[k])[5],
                          k ? 4.0 : 0.0);
            f << b;
        }
    }
    Proc alice({bin("tars-plan"), "send", "--key", key, "--lcm", kUrl, "--sender", "alice",
                dir + "/a.yaml"});
    ck_assert_msg(alice.wait_line("EXECUTING", 15000), "alice's plan did not start");

    // Held by alice while her plan is active; the age grows.
    long held = bus.wait_for(
        0, 10000, [](const Lease &l) { return l.holder == "alice" && l.expires_us == -1; });
    ck_assert_msg(held >= 0, "no TARS_STATUS named alice as the holder while her plan ran");
    ck_assert_int_ge(bus.seen[held].age_us, 0);
    std::string json, page;
    ck_assert_int_eq(run_status({"--once", "--json"}, &json), 0);
    ck_assert_int_eq(run_status({"--once"}, &page), 0);
    std::printf("during alice's plan:\n%s%s", json.c_str(), page.c_str());
    ck_assert_msg(json.find("\"lease\":{\"holder\":\"alice\",\"age_s\":") != std::string::npos,
                  "%s", json.c_str());
    ck_assert_msg(json.find("\"expires_in_s\":null}") != std::string::npos, "%s", json.c_str());
    ck_assert_msg(page.find("lease    held by 'alice' for ") != std::string::npos &&
                      page.find("; its plan is active") != std::string::npos,
                  "%s", page.c_str());

    // bob is refused, and the lease stays alice's.
    Proc bob({bin("tars-plan"), "send", "--key", key, "--lcm", kUrl, "--sender", "bob",
              dir + "/a.yaml"});
    std::string why;
    ck_assert_msg(bob.wait_line("LEASE_HELD", 15000, &why), "bob was not refused with LEASE_HELD");
    ck_assert_msg(why.find("alice") != std::string::npos, "%s", why.c_str());
    ck_assert_int_eq(bob.wait(10000), 1);
    const size_t after_bob = bus.seen.size();
    long still = bus.wait_for(after_bob, 5000, [](const Lease &) { return true; });
    ck_assert_int_ge(still, 0);
    ck_assert_str_eq(bus.seen[still].holder.c_str(), "alice");
    ck_assert_int_ge(bus.seen[still].age_us, bus.seen[held].age_us);

    // Her plan ends: the lease lapses after the grace, then it is free.
    // However her plan ends (COMPLETED; on a starved host the emulated link
    // may fault it: ABORTED), the lease then lapses the same way. The plan
    // running to the end is test_exec_e2e's business, not this test's.
    const std::string alice_out = alice.read_all(30000);
    const int alice_rc = alice.wait(10000);
    std::printf("alice (exit %d):\n%s", alice_rc, alice_out.c_str());
    ck_assert_msg(alice_out.find("COMPLETED") != std::string::npos ||
                      alice_out.find("ABORTED") != std::string::npos,
                  "alice's plan did not end: %s", alice_out.c_str());
    long lapsing = bus.wait_for(
        still, 10000, [](const Lease &l) { return l.holder == "alice" && l.expires_us > 0; });
    long freed = bus.wait_for(still, 10000, [](const Lease &l) { return l.holder.empty(); });
    ck_assert_msg(freed >= 0, "the lease never became free after alice's plan");
    if (lapsing >= 0) { // a status inside the 2 s grace (2 Hz: nearly always)
        ck_assert_int_lt(lapsing, freed);
        ck_assert_int_le(bus.seen[lapsing].expires_us, 2000000);
    } else {
        std::printf("no TARS_STATUS fell inside the 2 s grace (machine under load)\n");
    }
    ck_assert_int_eq(bus.seen[freed].age_us, 0);
    ck_assert_int_eq(bus.seen[freed].expires_us, 0);
    for (long i = held; i < freed; i++)
        ck_assert_msg(bus.seen[i].holder == "alice", "status %ld names '%s'", i,
                      bus.seen[i].holder.c_str());
    ck_assert_int_eq(run_status({"--once", "--json"}, &json), 0);
    ck_assert_msg(json.find("\"lease\":{\"holder\":null,\"age_s\":0.000,\"expires_in_s\":0.000}") !=
                      std::string::npos,
                  "%s", json.c_str());
    ck_assert_int_eq(run_status({"--once"}, &page), 0);
    ck_assert_msg(page.find("lease    free") != std::string::npos, "%s", page.c_str());

    // The HUD's feed named alice as another client, then free.
    kill(carol.p.pid, SIGINT);
    const std::string log = carol.read_all(15000);
    carol.wait(10000);
    std::printf("tars-client (carol):\n%s", log.c_str());
    const size_t a = log.find("tars-client: lease 'alice' (another client), ");
    ck_assert_msg(a != std::string::npos, "%s", log.c_str());
    ck_assert_msg(log.find("tars-client: lease free", a) != std::string::npos, "%s", log.c_str());
    ck_assert_int_eq(lab.wait(0) == -ETIMEDOUT, 1);           // the lab still runs
    if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) { /* leftover temp dir */
    }
}
END_TEST

int main()
{
    Suite *s = suite_create("lease");
    TCase *tc = tcase_create("lease");
    tcase_set_timeout(tc, 180);
    tcase_add_test(tc, two_senders_see_the_real_holder);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
