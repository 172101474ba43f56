// Whole sessions logged and replayed with LCM's own tools on the TARS
// channels: lcm-logger -> tars-client --log renders the very frames the live
// client composited (byte-identical PNGs), lcm-logplayer puts a log back on
// the bus for an unchanged client, and a truncated or corrupt log is
// reported with its byte offset, without a crash.
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "lab_test_support.hpp"
#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#ifndef TARS_LCM_BIN
#error "TARS_LCM_BIN must name the pinned LCM's bin directory"
#endif
#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif
#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace {

using labtest::bin;
using labtest::lcm_tool;
using labtest::Proc;
using labtest::url;

std::string make_tmpdir() { return labtest::make_tmpdir("logreplay"); }

std::string slurp(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::set<std::string> pngs(const std::string &dir)
{
    std::set<std::string> names;
    if (DIR *d = opendir(dir.c_str())) {
        while (dirent *e = readdir(d)) {
            std::string n = e->d_name;
            if (n.size() > 4 && n.compare(n.size() - 4, 4, ".png") == 0)
                names.insert(n);
        }
        closedir(d);
    }
    return names;
}

// One recorded session of the lab (4 s), with a live client rendering
// every pair it can into live_dir (no HUD: the HUD's data age is the one
// thing that depends on when a pair is drawn).
void record(const std::string &log, const std::string &live_dir, int port)
{
    Proc lab({bin("tars-lab"), "--lcm", url(port), "--motion", "demo"}, TEST_PROC_STDOUT, "ready");
    Proc logger({lcm_tool("lcm-logger"), "--lcm-url=" + url(port), "--channel=TARS_.*", "-f", log});
    Proc client({bin("tars-client"), "--headless", "--lcm", url(port), "--calib", TARS_LAB_CALIB,
                 "--out", live_dir, "--no-hud", "--duration", "4"});
    ck_assert_int_eq(client.wait(30000), 0);
    usleep(300000); // the logger flushes every 100 ms
}

int client_log(const std::string &log, const std::string &out, std::string *output,
               std::vector<std::string> extra = {})
{
    std::vector<std::string> args = {bin("tars-client"), "--headless", "--log", log, "--calib",
                                     TARS_LAB_CALIB, "--out", out, "--no-hud"};
    args.insert(args.end(), extra.begin(), extra.end());
    Proc p(args, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR);
    *output = p.drain(); // until the child closes its output, i.e. exits
    return p.wait(120000);
}

void rm_rf(const std::string &dir)
{
    std::string rm = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(rm.c_str()), 0);
}

} // namespace

START_TEST(test_logger_to_client_log_identical_frames)
{
    std::string dir = make_tmpdir(), log = dir + "/session.lcm";
    record(log, dir + "/live", 7851);
    std::string out;
    ck_assert_msg(client_log(log, dir + "/replay", &out) == 0, "tars-client --log: %s",
                  out.c_str());
    auto live = pngs(dir + "/live"), replay = pngs(dir + "/replay");
    long same = 0;
    for (const auto &n : live) {
        if (!replay.count(n))
            continue; // the live client's newest pair may be after the log ended
        ck_assert_msg(slurp(dir + "/live/" + n) == slurp(dir + "/replay/" + n),
                      "%s differs between live and --log", n.c_str());
        same++;
    }
    ck_assert_msg(same >= 20, "only %ld frames in common (live %zu, replay %zu)", same,
                  live.size(), replay.size());
    // The replay renders every pair of the log, also those live skipped.
    ck_assert_uint_ge(replay.size(), live.size() - 4);
    // Seeking by time: 2 s in, the first pairs are not rendered.
    std::string out2;
    ck_assert_int_eq(client_log(log, dir + "/seek", &out2, {"--seek", "2"}), 0);
    auto seek = pngs(dir + "/seek");
    ck_assert_msg(!seek.empty() && seek.size() < replay.size() * 3 / 4,
                  "--seek 2: %zu files, %zu without; output:\n%s", seek.size(), replay.size(),
                  out2.c_str());
    ck_assert(*seek.begin() > *replay.begin());
    rm_rf(dir);
}
END_TEST

START_TEST(test_logplayer_feeds_a_live_client)
{
    std::string dir = make_tmpdir(), log = dir + "/session.lcm";
    record(log, dir + "/live", 7852);
    // lcm-logplayer republishes the TARS channels; an unchanged client
    // listening there renders them.
    Proc player({lcm_tool("lcm-logplayer"), "--lcm-url=" + url(7853), log});
    Proc client({bin("tars-client"), "--headless", "--lcm", url(7853), "--calib", TARS_LAB_CALIB,
                 "--out", dir + "/played", "--no-hud", "--count", "10", "--timeout", "10"});
    ck_assert_int_eq(client.wait(30000), 0);
    ck_assert_uint_ge(pngs(dir + "/played").size(), 20); // 10 pairs, two eyes
    // And the pairs it got are the recorded ones, pixel for pixel.
    long same = 0;
    auto live = pngs(dir + "/live");
    for (const auto &n : pngs(dir + "/played"))
        if (live.count(n))
            same += slurp(dir + "/played/" + n) == slurp(dir + "/live/" + n) ? 1 : -1000;
    ck_assert_int_ge(same, 0);
    rm_rf(dir);
}
END_TEST

START_TEST(test_truncated_and_corrupt_logs)
{
    std::string dir = make_tmpdir(), log = dir + "/session.lcm";
    record(log, dir + "/live", 7854);
    std::string data = slurp(log);
    ck_assert_uint_gt(data.size(), 10u << 20);
    // Truncated in the middle of the file: somewhere inside an event.
    size_t cut = data.size() / 2 + 12345;
    {
        std::ofstream f(dir + "/truncated.lcm", std::ios::binary);
        f.write(data.data(), static_cast<std::streamsize>(cut));
    }
    std::string out;
    int rc = client_log(dir + "/truncated.lcm", dir + "/t", &out);
    ck_assert_msg(rc == 1, "truncated log: exit %d, output:\n%s", rc, out.c_str());
    ck_assert_msg(out.find("truncated") != std::string::npos &&
                      out.find("offset") != std::string::npos,
                  "no offset in:\n%s", out.c_str());
    // The offset named is a real event start before the cut.
    size_t at = out.find("at offset ");
    ck_assert(at != std::string::npos);
    long long off = std::atoll(out.c_str() + at + 10);
    ck_assert(off > 0 && static_cast<size_t>(off) < cut);
    ck_assert_int_eq(static_cast<unsigned char>(data[static_cast<size_t>(off)]), 0xED);
    ck_assert(!pngs(dir + "/t").empty()); // what came before was rendered

    // Corrupt: 4 kB of garbage over the start of an event a third in.
    std::string bad = data;
    size_t third = bad.find("\xED\xA1\xDA\x01", bad.size() / 3);
    ck_assert(third != std::string::npos);
    for (size_t i = 0; i < 4096; i++)
        bad[third + i] = static_cast<char>(0x3c ^ (i * 31));
    {
        std::ofstream f(dir + "/corrupt.lcm", std::ios::binary);
        f.write(bad.data(), static_cast<std::streamsize>(bad.size()));
    }
    rc = client_log(dir + "/corrupt.lcm", dir + "/c", &out);
    ck_assert_msg(rc == 1, "corrupt log: exit %d, output:\n%s", rc, out.c_str());
    std::string want = "offset " + std::to_string(third);
    ck_assert_msg(out.find(want) != std::string::npos, "'%s' not in:\n%s", want.c_str(),
                  out.c_str());
    // Pairs after the damage are rendered too.
    ck_assert_uint_gt(pngs(dir + "/c").size(), pngs(dir + "/t").size());

    // Not a log at all, and an empty file: one line, exit 1.
    {
        std::ofstream f(dir + "/junk.lcm", std::ios::binary);
        f << "this is not an LCM log\n";
        std::ofstream e(dir + "/empty.lcm", std::ios::binary);
    }
    ck_assert_int_eq(client_log(dir + "/junk.lcm", dir + "/j", &out), 1);
    ck_assert_msg(out.find("junk.lcm") != std::string::npos, "%s", out.c_str());
    ck_assert_int_eq(client_log(dir + "/empty.lcm", dir + "/e", &out), 1);
    ck_assert_int_eq(client_log(dir + "/missing.lcm", dir + "/m", &out), 1);
    ck_assert_msg(out.find("missing.lcm") != std::string::npos, "%s", out.c_str());
    rm_rf(dir);
}
END_TEST

int main()
{
    Suite *s = suite_create("log_replay");
    TCase *t = tcase_create("logs");
    tcase_set_timeout(t, 240);
    tcase_add_test(t, test_logger_to_client_log_identical_frames);
    tcase_add_test(t, test_logplayer_feeds_a_live_client);
    tcase_add_test(t, test_truncated_and_corrupt_logs);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
