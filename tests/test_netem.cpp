// tars-netem over real UDP multicast (tests/run_all.sh runs us in a private
// network namespace): the relay between two ports of one group, each
// impairment measured against its setting. Times are only checked where
// the relay guarantees them whatever the load (a delayed message is never
// early; a capped link never carries more than its rate); counts are
// checked against binomial bounds five sigmas wide.
#include <lcm/lcm.h>
#include <poll.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lab_test_support.hpp"
#include "proc_util.h"
#include "tars_time.h"

#include <check.h>
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

namespace {

using labtest::url;

// tars-netem relaying between two test ports; stopped at scope end.
std::vector<std::string> netem_args(int port_a, int port_b, std::vector<std::string> extra)
{
    std::vector<std::string> args = {labtest::bin("tars-netem"), "--in", url(port_a), "--out",
                                     url(port_b)};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
}
struct Netem : labtest::Proc {
    Netem(int port_a, int port_b, std::vector<std::string> extra)
        : Proc(netem_args(port_a, port_b, std::move(extra)), TEST_PROC_STDOUT, "ready")
    {
    }
};

// Received probes: sequence number -> receive times (several if duplicated).
struct Probe {
    lcm_t *lcm = nullptr;
    std::map<int64_t, std::vector<int64_t>> got;
    std::vector<int64_t> order; // sequence numbers in arrival order
    std::map<std::string, long> per_channel;
    explicit Probe(int port, const char *channels = "PROBE.*")
    {
        lcm = lcm_create(url(port).c_str());
        ck_assert_ptr_nonnull(lcm);
        lcm_subscription_t *s = lcm_subscribe(lcm, channels, on_msg, this);
        ck_assert_ptr_nonnull(s);
        lcm_subscription_set_queue_capacity(s, 100000);
    }
    ~Probe() { lcm_destroy(lcm); }
    static void on_msg(const lcm_recv_buf_t *rb, const char *channel, void *user)
    {
        Probe *p = static_cast<Probe *>(user);
        int64_t now = tars_mono_us(), seq = -1;
        if (rb->data_size >= 16)
            std::memcpy(&seq, rb->data, 8);
        p->got[seq].push_back(now);
        p->order.push_back(seq);
        p->per_channel[channel]++;
    }
    void pump(int ms)
    {
        int64_t end = tars_mono_us() + ms * 1000LL;
        while (tars_mono_us() < end)
            lcm_handle_timeout(lcm, 10);
    }
    long total() const
    {
        long n = 0;
        for (const auto &[s, v] : got)
            n += static_cast<long>(v.size());
        return n;
    }
};

// Sends n probes (seq, send time, padding to `bytes`) every gap_us, pumping
// the receivers in between; returns the send times.
std::vector<int64_t> send_probes(lcm_t *from, const char *channel, int n, size_t bytes,
                                 int64_t gap_us, std::vector<Probe *> pumps, int64_t first_seq = 0)
{
    std::vector<int64_t> sent;
    std::vector<unsigned char> buf(std::max<size_t>(bytes, 16), 0x5a);
    for (int i = 0; i < n; i++) {
        int64_t seq = first_seq + i, t = tars_mono_us();
        std::memcpy(buf.data(), &seq, 8);
        std::memcpy(buf.data() + 8, &t, 8);
        ck_assert_int_eq(lcm_publish(from, channel, buf.data(), static_cast<unsigned>(buf.size())), 0);
        sent.push_back(t);
        int64_t next = t + gap_us;
        do {
            for (Probe *p : pumps)
                lcm_handle_timeout(p->lcm, 0);
        } while (tars_mono_us() < next);
    }
    return sent;
}

int run_netem(std::vector<std::string> args)
{
    args.insert(args.begin(), std::string(TARS_BIN_DIR) + "/tars-netem");
    std::vector<char *> argv;
    for (auto &a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv.data(), nullptr, 0), 0);
    return test_proc_wait(&p, 10000);
}

} // namespace

START_TEST(test_relays_both_ways_without_echo)
{
    Netem n(7801, 7802, {});
    Probe a(7801), b(7802);
    send_probes(a.lcm, "PROBE_AB", 40, 100, 2000, {&a, &b});
    send_probes(b.lcm, "PROBE_BA", 40, 100, 2000, {&a, &b}, 1000);
    a.pump(1000);
    b.pump(300);
    // B sees each A message once, and its own 40; A likewise. A relay that
    // looped its output back would double (or storm) these counts.
    ck_assert_int_eq(b.per_channel["PROBE_AB"], 40);
    ck_assert_int_eq(b.per_channel["PROBE_BA"], 40);
    ck_assert_int_eq(a.per_channel["PROBE_BA"], 40);
    ck_assert_int_eq(a.per_channel["PROBE_AB"], 40);
    for (int64_t s = 0; s < 40; s++)
        ck_assert_int_eq(static_cast<int>(b.got[s].size()), 1);
}
END_TEST

START_TEST(test_large_messages_relayed)
{
    // A raw VGA stereo pair is 1.8 MB: many UDP fragments each way.
    Netem n(7803, 7804, {});
    Probe a(7803), b(7804);
    send_probes(a.lcm, "PROBE_BIG", 10, 1843200 + 4096, 40000, {&a, &b});
    b.pump(1500);
    ck_assert_int_eq(b.per_channel["PROBE_BIG"], 10);
}
END_TEST

START_TEST(test_delay_and_jitter)
{
    const double d = 200, j = 50;
    Netem n(7805, 7806, {"--delay-ms", "200", "--jitter-ms", "50"});
    Probe a(7805), b(7806);
    auto sent = send_probes(a.lcm, "PROBE_D", 100, 64, 10000, {&a, &b});
    b.pump(1500);
    ck_assert_int_eq(b.total(), 100);
    std::vector<double> delay_ms;
    for (int64_t s = 0; s < 100; s++)
        delay_ms.push_back((b.got[s][0] - sent[static_cast<size_t>(s)]) / 1000.0);
    std::sort(delay_ms.begin(), delay_ms.end());
    // Never earlier than the smallest delay the setting allows.
    ck_assert_msg(delay_ms.front() >= d - j - 1, "a message came %.1f ms after sending, "
                  "before delay - jitter = %.0f ms", delay_ms.front(), d - j);
    // Jitter spreads 100 uniform delays over most of its 100 ms window
    // (load only widens it); and the delay is the setting, not a multiple.
    ck_assert_msg(delay_ms.back() - delay_ms.front() >= j, "spread %.1f ms < jitter %.0f ms",
                  delay_ms.back() - delay_ms.front(), j);
    ck_assert_msg(delay_ms[50] < 3 * d, "median delay %.1f ms for a 200 ms setting", delay_ms[50]);
}
END_TEST

START_TEST(test_delay_four_seconds)
{
    Netem n(7807, 7808, {"--delay-ms", "4000"});
    Probe a(7807), b(7808);
    auto sent = send_probes(a.lcm, "PROBE_4S", 5, 64, 100000, {&a, &b});
    // Nothing yet: 0.5 s after sending, 4 s of delay are still ahead.
    ck_assert_int_eq(b.total(), 0);
    int64_t deadline = tars_mono_us() + 15000000;
    while (b.total() < 5 && tars_mono_us() < deadline)
        b.pump(100);
    ck_assert_int_eq(b.total(), 5);
    for (int64_t s = 0; s < 5; s++)
        ck_assert(b.got[s][0] - sent[static_cast<size_t>(s)] >= 4000000 - 1000);
}
END_TEST

START_TEST(test_loss)
{
    Netem n(7809, 7810, {"--loss", "30%"});
    Probe a(7809), b(7810);
    const int total = 2000;
    send_probes(a.lcm, "PROBE_L", total, 64, 500, {&a, &b});
    b.pump(1000);
    double kept = b.total() / static_cast<double>(total), sigma = std::sqrt(0.3 * 0.7 / total);
    ck_assert_msg(std::fabs(kept - 0.7) <= 5 * sigma, "kept %.3f of the messages with --loss 30%%",
                  kept);
}
END_TEST

START_TEST(test_duplicate)
{
    Netem n(7811, 7812, {"--duplicate", "0.25"});
    Probe a(7811), b(7812);
    const int total = 1000;
    send_probes(a.lcm, "PROBE_DUP", total, 64, 500, {&a, &b});
    b.pump(1000);
    long twice = 0;
    for (int64_t s = 0; s < total; s++) {
        ck_assert_msg(b.got[s].size() == 1 || b.got[s].size() == 2, "seq %lld arrived %zu times",
                      static_cast<long long>(s), b.got[s].size());
        twice += b.got[s].size() == 2;
    }
    double f = twice / static_cast<double>(total), sigma = std::sqrt(0.25 * 0.75 / total);
    ck_assert_msg(std::fabs(f - 0.25) <= 5 * sigma, "%.3f duplicated with --duplicate 0.25", f);
}
END_TEST

START_TEST(test_reorder)
{
    Netem n(7813, 7814, {"--delay-ms", "200", "--reorder", "0.2"});
    Probe a(7813), b(7814);
    const int total = 500;
    auto sent = send_probes(a.lcm, "PROBE_R", total, 64, 4000, {&a, &b});
    b.pump(1000);
    ck_assert_int_eq(b.total(), total);
    long skipped = 0, overtook = 0;
    for (int64_t s = 0; s < total; s++) {
        int64_t d = b.got[s][0] - sent[static_cast<size_t>(s)];
        skipped += d < 100000; // half the delay: it skipped the queue
    }
    for (size_t i = 1; i < b.order.size(); i++)
        overtook += b.order[i] < b.order[i - 1];
    double f = skipped / static_cast<double>(total), sigma = std::sqrt(0.2 * 0.8 / total);
    ck_assert_msg(std::fabs(f - 0.2) <= 5 * sigma, "%.3f skipped the delay with --reorder 0.2", f);
    // and they did overtake: arrival order is not sending order.
    ck_assert_int_gt(overtook, 0);
}
END_TEST

START_TEST(test_rate_cap)
{
    // 20 messages of 5000 bytes at 400 kbit/s: the k-th cannot leave before
    // (k + 1) * 100 ms after the first one reached the relay.
    Netem n(7815, 7816, {"--rate-kbit", "400"});
    Probe a(7815), b(7816);
    auto sent = send_probes(a.lcm, "PROBE_BW", 20, 5000, 0, {&a, &b});
    int64_t deadline = tars_mono_us() + 20000000;
    while (b.total() < 20 && tars_mono_us() < deadline)
        b.pump(100);
    ck_assert_int_eq(b.total(), 20);
    // LCM adds its own header to each message: 5000 bytes is a lower bound.
    const double tx_us = 5000 * 8 / 400e3 * 1e6;
    for (int64_t s = 0; s < 20; s++) {
        double after = static_cast<double>(b.got[s][0] - sent[0]);
        ck_assert_msg(after >= (s + 1) * tx_us - 1000, "message %lld through a 400 kbit/s link "
                      "%.0f ms after the first was sent, faster than the link",
                      static_cast<long long>(s), after / 1000);
    }
}
END_TEST

START_TEST(test_channels_and_impair_channels)
{
    Netem n(7817, 7818, {"--channels", "PROBE_(KEEP|SLOW|FAST).*", "--impair-channels",
                         "PROBE_SLOW.*", "--delay-ms", "500"});
    Probe a(7817), b(7818);
    send_probes(a.lcm, "PROBE_DROP", 5, 64, 1000, {&a, &b});
    send_probes(a.lcm, "PROBE_KEEP", 5, 64, 1000, {&a, &b}, 100);
    send_probes(a.lcm, "PROBE_SLOW", 1, 64, 0, {&a, &b}, 200);
    send_probes(a.lcm, "PROBE_FAST", 1, 64, 0, {&a, &b}, 300);
    b.pump(1500);
    ck_assert_int_eq(b.per_channel["PROBE_DROP"], 0); // not in --channels: not relayed
    ck_assert_int_eq(b.per_channel["PROBE_KEEP"], 5);
    // The unimpaired channel overtakes the delayed one sent before it.
    ck_assert_int_eq(b.per_channel["PROBE_SLOW"], 1);
    ck_assert_int_eq(b.per_channel["PROBE_FAST"], 1);
    ck_assert(b.got[300][0] < b.got[200][0]);
}
END_TEST

START_TEST(test_direction)
{
    Netem n(7819, 7820, {"--delay-ms", "500", "--direction", "a-to-b"});
    Probe a(7819), b(7820);
    send_probes(a.lcm, "PROBE_X", 1, 64, 0, {&a, &b}, 1);
    send_probes(b.lcm, "PROBE_Y", 1, 64, 0, {&a, &b}, 2);
    int64_t deadline = tars_mono_us() + 5000000;
    while ((b.got[1].empty() || a.got[2].empty()) && tars_mono_us() < deadline) {
        lcm_handle_timeout(a.lcm, 5);
        lcm_handle_timeout(b.lcm, 5);
    }
    ck_assert(!b.got[1].empty() && !a.got[2].empty());
    // B->A is not impaired: Y reached A long before X reached B.
    ck_assert(a.got[2][0] < b.got[1][0]);
}
END_TEST

START_TEST(test_cli)
{
    ck_assert_int_eq(run_netem({"--help"}), 0);
    ck_assert_int_eq(run_netem({"--out", url(7821)}), 2);
    ck_assert_int_eq(run_netem({"--in", url(7821), "--out", url(7821)}), 2);
    ck_assert_int_eq(run_netem({"--in", url(7821), "--out", url(7822), "--loss", "1.5"}), 2);
    ck_assert_int_eq(run_netem({"--in", url(7821), "--out", url(7822), "--preset", "moon"}), 2);
    ck_assert_int_eq(run_netem({"--in", url(7821), "--out", url(7822), "--direction", "up"}), 2);
    ck_assert_int_eq(run_netem({"--in", url(7821), "--out", url(7822), "--channels", "("}), 2);
    ck_assert_int_eq(run_netem({"--in", "tcp://x", "--out", url(7822)}), 2);
}
END_TEST

START_TEST(test_preset_lan_2005)
{
    // The thesis's LAN: 100 Mbit/s. A 1.8 MB pair takes >= 147 ms on it.
    Netem n(7823, 7824, {"--preset", "lan-2005"});
    Probe a(7823), b(7824);
    auto sent = send_probes(a.lcm, "PROBE_LAN", 3, 1843200, 0, {&a, &b});
    int64_t deadline = tars_mono_us() + 10000000;
    while (b.total() < 3 && tars_mono_us() < deadline)
        b.pump(50);
    ck_assert_int_eq(b.total(), 3);
    ck_assert(b.got[2][0] - sent[0] >= 3 * 147456 - 1000);
}
END_TEST

int main()
{
    Suite *s = suite_create("netem");
    TCase *t = tcase_create("relay");
    tcase_set_timeout(t, 60);
    tcase_add_test(t, test_cli);
    tcase_add_test(t, test_relays_both_ways_without_echo);
    tcase_add_test(t, test_large_messages_relayed);
    tcase_add_test(t, test_delay_and_jitter);
    tcase_add_test(t, test_delay_four_seconds);
    tcase_add_test(t, test_loss);
    tcase_add_test(t, test_duplicate);
    tcase_add_test(t, test_reorder);
    tcase_add_test(t, test_rate_cap);
    tcase_add_test(t, test_channels_and_impair_channels);
    tcase_add_test(t, test_direction);
    tcase_add_test(t, test_preset_lan_2005);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
