// tars-client: the operator's side. Receives TARS_STEREO, draws the actual
// arm at the joint state carried with each pair, the phantom, the plan's
// ghosts and the scene into both images (the frame pipeline,
// frame_pipeline.hpp), and shows them in the operator's window (client/ui/,
// docs/operator.md) or, with --headless, writes them as PNG files.
// This file only wires the options to the parts.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "host_check.h"
#include "client_options.hpp"
#include "client_setup.hpp"
#include "frame_pipeline.hpp"
#include "headless_loop.hpp"
#include "lcm_input.hpp"
#include "lcm_url.hpp"
#include "operator/plan_check.hpp"
#include "operator/plan_doc.hpp"
#include "operator_session.hpp"
#include "plan_ghost.hpp"
#include "stage_stamps.hpp"
#include "ui/window_loop.hpp"

namespace
{
const char *prog = "tars-client";
} // namespace

int main(int argc, char **argv)
{
    using namespace tars::client;
    Options o;
    if (int rc = parse_client_args(argc, argv, &o))
        return rc < 0 ? 0 : rc;

    std::string err;
    PipelineSetup setup;
    if (!build_pipeline_setup(prog, o, &setup, &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 2; // files the command line names (robot, scene, calibration): configuration
    }
    // The operator's session (window, or headless with --script) loads
    // --plan itself: a plan that does not parse is then a message, not an exit.
    const bool session = !o.headless || !o.script_file.empty();
    PlanGhost ghost;
    if (!o.plan_file.empty() && !session) {
        if (!load_plan_ghost(o.plan_file, setup.robot, {}, &ghost, &err)) {
            std::fprintf(stderr, "%s: --plan %s\n", prog, err.c_str());
            return 2;
        }
        highlight_plan(prog, "--plan " + o.plan_file, setup, &ghost);
        // The checks the window runs (no measured pose here: the start-state
        // rule needs the operator's session), said and drawn red.
        tars::op::PlanDoc doc;
        if (tars::op::load_plan_doc(o.plan_file, &doc, &err)) {
            tars::kin::CollisionChecker cc(setup.robot, setup.overlay.collision);
            const auto chk =
                tars::op::check_plan(doc, setup.robot, cc, setup.overlay.scene, std::nullopt);
            std::vector<bool> fails;
            for (const auto &sc : chk.segments)
                fails.push_back(!sc.ok);
            for (const std::string &line : tars::op::check_failure_lines(chk))
                std::fprintf(stderr, "%s: --plan %s: %s\n", prog, o.plan_file.c_str(),
                             line.c_str());
            mark_plan_problems(setup.robot, fails, false, &ghost);
        }
    }
    auto pipeline = FramePipeline::create(setup, &err);
    if (!pipeline) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    pipeline->set_plan(std::move(ghost.ghosts), std::move(ghost.ghosts_hot), std::move(ghost.trail),
                       std::move(ghost.trail_hot));
    std::string warning;
    if (!check_lcm_url(o.lcm_url, 2 * 640 * 480 * 3, &warning, &err)) {
        std::fprintf(stderr, "%s: --lcm %s\n", prog, err.c_str());
        return 2;
    }
    const bool from_log = !o.log_file.empty();
    if (!warning.empty() && !from_log)
        std::fprintf(stderr, "%s: warning: %s\n", prog, warning.c_str());
    char route_err[512];
    if (!from_log && tars_lcm_route_check(o.lcm_url.c_str(), route_err, sizeof route_err) < 0) {
        std::fprintf(stderr, "%s: %s\n", prog, route_err);
        return 1;
    }
    // --log needs no network: a private in-process bus.
    lcm::LCM lcm(from_log ? "memq://" : o.lcm_url);
    if (!lcm.good()) {
        std::fprintf(stderr, "%s: --lcm '%s': cannot open this LCM URL\n", prog, o.lcm_url.c_str());
        return 2;
    }
    LcmInput in;
    in.subscribe(lcm);
    // Stage timestamps for tars-latency (docs/latency.md), live only; the
    // window publishes each pair's once it is on the screen.
    std::unique_ptr<tars::latency::StageReporter> stamps;
    if (o.stamps && !from_log) {
        stamps = std::make_unique<tars::latency::StageReporter>(&lcm);
        pipeline->set_stamps(stamps.get(), !o.headless);
    }
    if (!session)
        return run_headless(prog, o, lcm, in, *pipeline, nullptr);
    auto s = OperatorSession::create(prog, o, setup, lcm, &err);
    if (!s) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 2;
    }
    if (o.headless)
        return run_headless(prog, o, lcm, in, *pipeline, s.get());
    return tars::ui::run_window(prog, o, lcm, in, *pipeline, *s);
}
