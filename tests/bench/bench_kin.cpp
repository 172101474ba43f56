// bench_kin: per-call medians of forward kinematics and all-branch analytic
// IK on the PUMA 560, with the generic DH product and the numeric IK as
// baselines, and FK of the same arm as a generic (URDF-style) chain. Prints
// one flat JSON object (tests/bench/run_bench.sh collects it).
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/robot_model.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <time.h>
#include <vector>

using namespace tars::kin;

namespace {

double now_ns() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

volatile double g_sink; // keeps the optimiser from dropping the work

// Median over `reps` batches of the mean time per call within a batch; the
// inputs cycle through a table of random configurations so branch
// prediction cannot learn one answer.
template <class F> double median_ns(int reps, int batch, F &&call) {
    std::vector<double> t;
    t.reserve(static_cast<size_t>(reps));
    for (int r = 0; r < reps; ++r) {
        const double t0 = now_ns();
        double acc = 0;
        for (int i = 0; i < batch; ++i) acc += call(i);
        t.push_back((now_ns() - t0) / batch);
        g_sink = acc;
    }
    std::nth_element(t.begin(), t.begin() + reps / 2, t.end());
    return t[static_cast<size_t>(reps / 2)];
}

} // namespace

int main(int argc, char **argv) {
    if (argc > 1 && (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))) {
        std::printf("usage: bench_kin\n"
                    "Prints {\"fk_ns\", \"ik_all_ns\", baselines, ratios, \"fk_chain_ns\"} as one JSON object.\n");
        return 0;
    }
    const RobotModel m = RobotModel::puma560();
    std::mt19937_64 rng(42);
    constexpr int kTable = 1024;
    std::vector<JointVector> qs(kTable);
    std::vector<Eigen::Isometry3d> poses(kTable);
    for (int n = 0; n < kTable; ++n) {
        for (int i = 0; i < kJoints; ++i) {
            std::uniform_real_distribution<double> u(m.limits(i).min, m.limits(i).max);
            qs[static_cast<size_t>(n)][i] = u(rng);
        }
        poses[static_cast<size_t>(n)] = tool_pose(m, qs[static_cast<size_t>(n)]);
    }
    const JointVector ref = JointVector::Zero();
    auto at = [](int i) { return static_cast<size_t>(i & (kTable - 1)); };

    const double fk = median_ns(101, 20000, [&](int i) { return flange_pose(m, qs[at(i)]).translation().x(); });
    const double fk_generic =
        median_ns(101, 20000, [&](int i) { return flange_pose_reference(m, qs[at(i)]).translation().x(); });
    const double frames =
        median_ns(101, 20000, [&](int i) { return link_frames(m, qs[at(i)])[6].translation().x(); });
    const double ik = median_ns(101, 5000, [&](int i) {
        const IkResult r = ik_analytic(m, poses[at(i)], ref);
        return r.count > 0 ? r.solutions[0].q[0] : 0.0;
    });
    // Numeric IK seeded 0.1 rad from the answer: one branch, for the ratio.
    const double ik_num = median_ns(21, 200, [&](int i) {
        return ik_numeric(m, poses[at(i)], qs[at(i)] + JointVector::Constant(0.1)).q[0];
    });
    // The PUMA as a generic chain, as a URDF written from its DH table loads
    // before the DH detection: joint i's origin = the fixed part of DH row
    // i-1, axis z. What a non-PUMA URDF arm costs per FK call.
    RobotDescription cd = m.description();
    cd.kind = ModelKind::kChain;
    for (int i = 1; i < kJoints; ++i) {
        const DhRow &r = m.dh(i - 1);
        cd.chain[static_cast<size_t>(i)].origin = Eigen::Translation3d(0, 0, r.d) *
                                                  Eigen::Translation3d(r.a, 0, 0) *
                                                  Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
    }
    std::string why;
    const auto chain = RobotModel::create(cd, &why);
    if (!chain) {
        std::fprintf(stderr, "bench_kin: chain model: %s\n", why.c_str());
        return 1;
    }
    const double fk_chain =
        median_ns(101, 20000, [&](int i) { return flange_pose(*chain, qs[at(i)]).translation().x(); });
    std::printf("{\"fk_ns\": %.1f, \"fk_generic_dh_ns\": %.1f, \"fk_speedup_vs_generic\": %.2f, "
                "\"link_frames_ns\": %.1f, \"ik_all_ns\": %.1f, \"ik_numeric_one_branch_ns\": %.1f, "
                "\"ik_all_speedup_vs_numeric_one\": %.1f, \"fk_chain_ns\": %.1f}\n",
                fk, fk_generic, fk_generic / fk, frames, ik, ik_num, ik_num / ik, fk_chain);
    return 0;
}
