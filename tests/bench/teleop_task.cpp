// teleop_task: one run of the delay experiment of docs/latency.md ("Direct
// teleoperation against plan-then-execute"), and the plot of all runs.
//
//   teleop_task run --mode teleop|plan --robot-lcm URL_A --operator-lcm URL_B
//                   --key FILE --delay-s D [--seed N]      -> one JSON line
//   teleop_task plot --csv FILE --png FILE
//
// A scripted operator at the operator site (bus B, behind tars-netem) does a
// tapping task: bring the tool to four targets in turn, each to within
// kTolRad per joint, judged from the arm it SEES (TARS_JOINT_STATE through
// the relay, so D late). Its hand is human-like: each move aims at the goal
// with a random error of 8 % of the distance plus 2 mrad, takes 0.3 s +
// distance / 0.6 rad/s along a minimum-jerk profile, and is followed by a
// wait until the seen arm has caught up with the master (move and wait).
//   teleop: the moves are on the master arm (TARS_MASTER_ARM, dead-man held)
//           and tars-teleop streams them to the real arm; the feedback is
//           the real arm, 2 D after each move.
//   plan:   the same hand rehearses on the phantom (local, no delay: the
//           wait is a 0.2 s look), then sends the rehearsed poses as one
//           signed plan and waits for COMPLETED (D there, D back).
// Tool-path error: the real arm's flange (TARS_JOINT_STATE on bus A, the
// robot side, undelayed) against the intended path, the straight segments
// between the targets' flange positions.
#include "plan_link.hpp"
#include "tars_time.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <lcm/lcm.h>
#include <poll.h>

#include "plan.h"
#include "robot_model.h"
#include "tars_joint_state_t.h"
#include "tars_master_arm_t.h"
#include "tars_plan_status_t.h"

namespace
{

constexpr double kDeg = M_PI / 180.0;
constexpr double kTolRad = 0.01;
const double kStart[6] = {0, 45 * kDeg, -180 * kDeg, 0, 45 * kDeg, 0}; // the emulator's
// Offsets of the four targets from the start (rad): a tapping pattern.
const double kTargets[4][6] = {{0.40, 0.10, -0.10, 0, 0, 0},
                               {0.40, -0.15, 0.15, 0, 0.1, 0},
                               {-0.20, -0.10, 0.10, 0, 0.1, 0},
                               {0.00, 0.05, -0.05, 0, 0, 0}};

using Q = std::array<double, 6>;

struct Arm {
    Q q{};
    int64_t n = 0;
    std::vector<std::pair<int64_t, Q>> path; // bus A only
    bool record = false;
};

void on_joints(const lcm_recv_buf_t *, const char *, const tars_joint_state_t *m, void *user)
{
    auto *a = static_cast<Arm *>(user);
    if (m->num_joints != 6)
        return;
    for (int j = 0; j < 6; j++)
        a->q[j] = m->q[j];
    a->n++;
    if (a->record)
        a->path.emplace_back(tars_mono_us(), a->q);
}

double qdist(const Q &a, const Q &b)
{
    double d = 0;
    for (int j = 0; j < 6; j++)
        d = std::max(d, std::fabs(a[j] - b[j]));
    return d;
}

struct Run {
    lcm_t *a = nullptr, *b = nullptr;
    Arm seen, real;
    tars::plan::PlanLink link;
    std::mt19937 rng;
    int32_t master_seq = 0;
    int moves = 0;
    robot_model_t model;
    int64_t deadline_us = 0;
    std::string failure;

    // The server ended the teleop session (a fault, a stop): the run failed.
    bool teleop_ended()
    {
        for (const tars::plan::PlanStatus &s : link.take_statuses())
            if (s.reason.rfind("teleop:", 0) == 0 &&
                (s.state == TARS_PLAN_STATUS_T_ABORTED || s.state == TARS_PLAN_STATUS_T_STOPPED ||
                 s.state == TARS_PLAN_STATUS_T_REJECTED))
                failure = std::string(tars::plan::plan_state_name(s.state)) + ": " + s.reason;
        if (failure.empty() && tars_mono_us() > deadline_us)
            failure = "no completion before the deadline";
        return !failure.empty();
    }

    void pump(int ms)
    {
        int64_t end = tars_mono_us() + int64_t(ms) * 1000;
        for (;;) {
            int64_t left = end - tars_mono_us();
            if (left <= 0)
                return;
            pollfd p[2] = {{lcm_get_fileno(a), POLLIN, 0}, {lcm_get_fileno(b), POLLIN, 0}};
            if (poll(p, 2, int(left / 1000) + 1) > 0) {
                if (p[0].revents & POLLIN)
                    lcm_handle(a);
                if (p[1].revents & POLLIN)
                    lcm_handle(b);
            }
        }
    }

    void master(const Q &q, bool deadman)
    {
        int32_t counts[6] = {0};
        tars_master_arm_t m{};
        m.utime = tars_wall_us();
        m.sample_us = tars_mono_us();
        m.seq = ++master_seq;
        m.link_state = TARS_MASTER_ARM_T_LINK_OK;
        m.buttons = deadman ? TARS_MASTER_ARM_T_BUTTON_ENABLE : 0;
        m.num_joints = 6;
        m.counts = counts;
        m.q = const_cast<double *>(q.data());
        tars_master_arm_t_publish(b, "TARS_MASTER_ARM", &m);
    }

    // Where the hand lands when it aims at goal from here.
    Q aim(const Q &from, const Q &goal)
    {
        std::normal_distribution<double> n01(0.0, 1.0);
        Q q;
        for (int j = 0; j < 6; j++) {
            double d = goal[j] - from[j];
            q[j] = goal[j] + n01(rng) * (0.08 * std::fabs(d) + 0.002);
        }
        return q;
    }

    // One minimum-jerk hand move; each 10 ms sample goes to `sink`.
    template <class F> void hand_move(const Q &from, const Q &to, F sink)
    {
        double T = 0.3 + qdist(from, to) / 0.6;
        int n = std::max(1, int(T / 0.01));
        for (int k = 1; k <= n; k++) {
            double s = double(k) / n, m = s * s * s * (10 - 15 * s + 6 * s * s);
            Q q;
            for (int j = 0; j < 6; j++)
                q[j] = from[j] + (to[j] - from[j]) * m;
            sink(q);
        }
        moves++;
    }
};

Q target(int k)
{
    Q q;
    for (int j = 0; j < 6; j++)
        q[j] = kStart[j] + kTargets[k][j];
    return q;
}

void flange(const robot_model_t *m, const Q &q, double p[3])
{
    double T[16];
    robot_fk(m, q.data(), T);
    p[0] = T[3];
    p[1] = T[7];
    p[2] = T[11];
}

double seg_dist(const double p[3], const double a[3], const double b[3])
{
    double ab[3], ap[3], l2 = 0, t = 0;
    for (int i = 0; i < 3; i++) {
        ab[i] = b[i] - a[i];
        ap[i] = p[i] - a[i];
        l2 += ab[i] * ab[i];
        t += ap[i] * ab[i];
    }
    t = l2 > 0 ? std::clamp(t / l2, 0.0, 1.0) : 0;
    double d = 0;
    for (int i = 0; i < 3; i++) {
        double e = a[i] + t * ab[i] - p[i];
        d += e * e;
    }
    return std::sqrt(d);
}

// Teleop: move and wait on the master arm; the feedback is the real arm, late.
bool run_teleop(Run &r)
{
    Q master{};
    for (int j = 0; j < 6; j++)
        master[j] = kStart[j];
    for (int i = 0; i < 30; i++) { // dead-man up, aligned with the arm
        r.master(master, false);
        r.pump(10);
    }
    for (int k = 0; k < 4; k++) {
        Q goal = target(k);
        for (int attempt = 0; attempt < 12; attempt++) {
            if (qdist(r.seen.q, goal) <= kTolRad)
                break;
            // Aim from what the operator sees; the hand starts where it is.
            Q to = r.aim(r.seen.q, goal);
            r.hand_move(master, to, [&](const Q &q) {
                r.master(q, true);
                r.pump(10);
            });
            master = to;
            // Wait for the arm (as seen) to catch up with the master.
            while (qdist(r.seen.q, master) > 0.002) {
                if (r.teleop_ended())
                    return false;
                r.master(master, true);
                r.pump(10);
            }
            for (int i = 0; i < 20; i++) { // a 0.2 s look
                r.master(master, true);
                r.pump(10);
            }
        }
        if (qdist(r.seen.q, goal) > kTolRad)
            return false;
    }
    for (int i = 0; i < 30; i++) { // dead-man released: the session ends
        r.master(master, false);
        r.pump(10);
    }
    return true;
}

// Plan: rehearse on the phantom (no delay), then one plan, then wait.
bool run_plan(Run &r, const char **why)
{
    Q phantom;
    for (int j = 0; j < 6; j++)
        phantom[j] = kStart[j];
    Q start = r.seen.q;
    std::vector<Q> way{start};
    for (int k = 0; k < 4; k++) {
        Q goal = target(k);
        for (int attempt = 0; attempt < 12 && qdist(phantom, goal) > kTolRad; attempt++) {
            Q to = r.aim(phantom, goal);
            r.hand_move(phantom, to, [&](const Q &) { r.pump(10); });
            phantom = to;
            r.pump(200); // a look at the phantom
        }
        way.push_back(phantom);
    }
    // Timing: each segment slow enough for the server's limits; validated
    // with the server's own code before it is sent, slowed until it passes.
    plan_t *p = plan_create(6, int(way.size()));
    p->plan_id = tars_wall_us();
    std::snprintf(p->robot, sizeof p->robot, "%s", r.model.name);
    plan_rules_t rules;
    plan_rules_default(&rules);
    double scale = 1.0;
    plan_verdict_t v{};
    for (int tries = 0; tries < 20; tries++, scale *= 1.25) {
        double t = 0;
        for (size_t k = 0; k < way.size(); k++) {
            if (k > 0) {
                // About the hand's own pace (0.6 rad/s), well inside the limits.
                double h = 0.4;
                for (int j = 0; j < 6; j++) {
                    double d = std::fabs(way[k][j] - way[k - 1][j]);
                    h = std::max({h, 2.5 * d / r.model.vel_max[j],
                                  1.5 * std::sqrt(6 * d / r.model.acc_max[j])});
                }
                t += h * scale;
            }
            p->t[k] = t;
            for (int j = 0; j < 6; j++)
                plan_q(p, int(k))[j] = way[k][j];
            p->gripper[k] = 1.0;
        }
        if (plan_validate(&rules, &r.model, p, start.data(), &v) == PLAN_OK)
            break;
    }
    if (v.code != PLAN_OK) {
        *why = "no valid timing";
        plan_destroy(p);
        return false;
    }
    uint8_t hash[32];
    r.link.take_statuses();
    r.link.send_plan(p, hash);
    plan_destroy(p);
    int64_t last_hb = 0, give_up = tars_mono_us() + 60000000;
    while (tars_mono_us() < give_up) {
        if (tars_mono_us() - last_hb >= tars::plan::kHeartbeatUs) {
            r.link.send_command(TARS_COMMAND_T_HEARTBEAT, 0);
            last_hb = tars_mono_us();
        }
        r.pump(10);
        for (const tars::plan::PlanStatus &s : r.link.take_statuses()) {
            if (std::memcmp(s.hash, hash, 32) != 0)
                continue;
            if (s.state == TARS_PLAN_STATUS_T_COMPLETED)
                return true;
            if (tars::plan::plan_state_final(s.state)) {
                std::fprintf(stderr, "teleop_task: plan %s: %s\n",
                             tars::plan::plan_state_name(s.state), s.reason.c_str());
                *why = "plan not completed";
                return false;
            }
        }
    }
    *why = "no COMPLETED in 60 s";
    return false;
}

std::string json_safe(const char *s)
{
    std::string o;
    for (; *s; ++s)
        if (*s != '"' && *s != '\\' && static_cast<unsigned char>(*s) >= 32)
            o += *s;
    return o;
}

int cmd_run(int argc, char **argv)
{
    std::string mode, url_a, url_b, key;
    double delay_s = 0;
    unsigned seed = 1;
    for (int i = 0; i + 1 < argc; i += 2) {
        std::string k = argv[i], v = argv[i + 1];
        if (k == "--mode")
            mode = v;
        else if (k == "--robot-lcm")
            url_a = v;
        else if (k == "--operator-lcm")
            url_b = v;
        else if (k == "--key")
            key = v;
        else if (k == "--delay-s")
            delay_s = std::atof(v.c_str());
        else if (k == "--seed")
            seed = unsigned(std::atoi(v.c_str()));
    }
    if ((mode != "teleop" && mode != "plan") || url_a.empty() || url_b.empty() || key.empty()) {
        std::fprintf(stderr, "teleop_task: run --mode teleop|plan --robot-lcm URL_A "
                             "--operator-lcm URL_B --key FILE --delay-s D [--seed N]\n");
        return 2;
    }
    Run r;
    r.rng.seed(seed);
    robot_model_puma560(&r.model);
    r.a = lcm_create(url_a.c_str());
    r.b = lcm_create(url_b.c_str());
    if (!r.a || !r.b) {
        std::fprintf(stderr, "teleop_task: cannot open %s / %s\n", url_a.c_str(), url_b.c_str());
        return 1;
    }
    tars_joint_state_t_subscribe(r.a, "TARS_JOINT_STATE", on_joints, &r.real);
    tars_joint_state_t_subscribe(r.b, "TARS_JOINT_STATE", on_joints, &r.seen);
    std::string err;
    if (!r.link.open(key.c_str(), tars::plan::default_sender("teleop-task"), r.b, &err)) {
        std::fprintf(stderr, "teleop_task: %s\n", err.c_str());
        return 2;
    }
    // The operator sees the arm (through the relay) before starting.
    int64_t wait_until = tars_mono_us() + int64_t((delay_s + 5) * 1e6);
    while (r.seen.n < 10 && tars_mono_us() < wait_until)
        r.pump(20);
    if (r.seen.n < 10 || qdist(r.seen.q, Q{kStart[0], kStart[1], kStart[2], kStart[3], kStart[4],
                                           kStart[5]}) > 1e-3) {
        std::fprintf(stderr, "teleop_task: the arm is not seen at the start pose\n");
        return 1;
    }
    r.real.record = true;
    int64_t t0 = tars_mono_us();
    const char *why = "task not completed";
    r.deadline_us = t0 + int64_t((60 + 40 * delay_s) * 1e6);
    r.link.take_statuses();
    bool ok = mode == "teleop" ? run_teleop(r) : run_plan(r, &why);
    if (!ok && !r.failure.empty())
        why = r.failure.c_str();
    double completion = (tars_mono_us() - t0) * 1e-6;
    r.pump(200);
    r.real.record = false;
    // Path error of the real arm's flange, over the samples where it moved.
    std::vector<std::array<double, 3>> goal_p;
    double p0[3];
    flange(&r.model, Q{kStart[0], kStart[1], kStart[2], kStart[3], kStart[4], kStart[5]}, p0);
    goal_p.push_back({p0[0], p0[1], p0[2]});
    for (int k = 0; k < 4; k++) {
        double p[3];
        flange(&r.model, target(k), p);
        goal_p.push_back({p[0], p[1], p[2]});
    }
    double sum = 0, worst = 0;
    long n = 0;
    for (const auto &s : r.real.path) {
        double p[3];
        flange(&r.model, s.second, p);
        double d = 1e9;
        for (size_t k = 0; k + 1 < goal_p.size(); k++)
            d = std::min(d, seg_dist(p, goal_p[k].data(), goal_p[k + 1].data()));
        sum += d;
        worst = std::max(worst, d);
        n++;
    }
    Q last = r.real.q;
    double pl[3], pt[3];
    flange(&r.model, last, pl);
    flange(&r.model, target(3), pt);
    double final_mm =
        1e3 * std::sqrt((pl[0] - pt[0]) * (pl[0] - pt[0]) + (pl[1] - pt[1]) * (pl[1] - pt[1]) +
                        (pl[2] - pt[2]) * (pl[2] - pt[2]));
    std::printf("{\"mode\": \"%s\", \"delay_s\": %.3f, \"seed\": %u, \"completed\": %s, "
                "\"completion_s\": %.3f, \"path_error_mean_mm\": %.2f, "
                "\"path_error_max_mm\": %.2f, \"final_error_mm\": %.2f, \"hand_moves\": %d, "
                "\"samples\": %ld, \"note\": \"%s\"}\n",
                mode.c_str(), delay_s, seed, ok ? "true" : "false", completion,
                n ? 1e3 * sum / n : 0.0, 1e3 * worst, final_mm, r.moves, n,
                ok ? "" : json_safe(why).c_str());
    if (!ok)
        std::fprintf(stderr, "teleop_task: %s\n", why);
    std::fflush(stdout);
    return ok ? 0 : 1; // the handles go with the process (the link still holds b)
}

// plot: CSV lines "mode,delay_s,completion_s,path_error_mean_mm" -> PNG.
int cmd_plot(int argc, char **argv)
{
    std::string csv, png;
    for (int i = 0; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--csv"))
            csv = argv[i + 1];
        else if (!std::strcmp(argv[i], "--png"))
            png = argv[i + 1];
    }
    std::ifstream in(csv);
    if (!in || png.empty()) {
        std::fprintf(stderr, "teleop_task: plot --csv FILE --png FILE (cannot read '%s')\n",
                     csv.c_str());
        return 2;
    }
    std::map<std::string, std::vector<std::array<double, 3>>> series;
    std::string line;
    while (std::getline(in, line)) {
        std::stringstream ss(line);
        std::string mode, f;
        std::array<double, 3> v{};
        if (!std::getline(ss, mode, ','))
            continue;
        bool good = true;
        for (int i = 0; i < 3 && good; i++)
            good = std::getline(ss, f, ',') && (v[i] = std::atof(f.c_str()), true);
        if (good && (mode == "teleop" || mode == "plan"))
            series[mode].push_back(v);
    }
    const int W = 1000, H = 440, pad = 60;
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    const char *titles[2] = {"task completion time (s)", "tool-path error, mean (mm)"};
    for (int panel = 0; panel < 2; panel++) {
        int x0 = panel * W / 2 + pad, x1 = (panel + 1) * W / 2 - 20, y0 = 40, y1 = H - pad;
        double ymax = 1;
        for (auto &s : series)
            for (auto &v : s.second)
                ymax = std::max(ymax, v[1 + panel] * 1.15);
        ymax = 4 * std::ceil(ymax / 4); // ticks at whole numbers
        cv::rectangle(img, {x0, y0}, {x1, y1}, cv::Scalar(0, 0, 0));
        cv::putText(img, titles[panel], {x0, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
                    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        for (int i = 0; i <= 4; i++) { // x: delay 0..4 s
            int x = x0 + (x1 - x0) * i / 4;
            cv::putText(img, std::to_string(i), {x - 4, y1 + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                        cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
            char lab[32];
            std::snprintf(lab, sizeof lab, "%.0f", ymax * i / 4);
            int y = y1 - (y1 - y0) * i / 4;
            cv::putText(img, lab, {x0 - 40, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                        cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        }
        cv::putText(img, "one-way delay (s)", {(x0 + x1) / 2 - 60, y1 + 40},
                    cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        int row = 0;
        for (auto &s : series) {
            cv::Scalar c = s.first == "teleop" ? cv::Scalar(40, 40, 220) : cv::Scalar(200, 120, 0);
            auto pts = s.second;
            std::sort(pts.begin(), pts.end());
            cv::Point prev(-1, -1);
            for (auto &v : pts) {
                cv::Point pt(x0 + int((x1 - x0) * v[0] / 4.0),
                             y1 - int((y1 - y0) * v[1 + panel] / ymax));
                cv::circle(img, pt, 4, c, cv::FILLED, cv::LINE_AA);
                if (prev.x >= 0)
                    cv::line(img, prev, pt, c, 2, cv::LINE_AA);
                prev = pt;
            }
            cv::putText(img, s.first == "teleop" ? "direct teleoperation" : "plan then execute",
                        {x0 + 10, y0 + 20 + 20 * row++}, cv::FONT_HERSHEY_SIMPLEX, 0.5, c, 1,
                        cv::LINE_AA);
        }
    }
    if (!cv::imwrite(png, img)) {
        std::fprintf(stderr, "teleop_task: cannot write %s\n", png.c_str());
        return 1;
    }
    return 0;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc >= 2 && !std::strcmp(argv[1], "run"))
        return cmd_run(argc - 2, argv + 2);
    if (argc >= 2 && !std::strcmp(argv[1], "plot"))
        return cmd_plot(argc - 2, argv + 2);
    std::fprintf(stderr, "usage: teleop_task run ... | plot --csv FILE --png FILE\n");
    return 2;
}
