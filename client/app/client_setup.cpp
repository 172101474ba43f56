#include "client_setup.hpp"
#include "registration_hook.hpp"

#include <cmath>
#include <cstdio>

#include "render/scene_file.hpp"

namespace tars::client
{

void highlight_plan(const char *prog, const std::string &what, const PipelineSetup &setup,
                    PlanGhost *ghost)
{
    // Waypoints whose arm would hit the scene or itself: those links red.
    tars::kin::CollisionChecker cc(setup.robot, setup.overlay.collision);
    highlight_ghost_collisions(cc, setup.robot, setup.overlay.scene, ghost);
    if (!prog)
        return;
    for (size_t k = 0; k < ghost->waypoint_collision.size(); ++k) {
        const auto &r = ghost->waypoint_collision[k];
        std::string links;
        for (int i = 1; i < 8; ++i)
            if (r.hit[static_cast<size_t>(i)])
                links += (links.empty() ? "" : ",") +
                         (i == 7 ? std::string("gripper") : std::to_string(i));
        if (!links.empty())
            std::fprintf(stderr,
                         "%s: warning: %s: waypoints[%zu] collides (links %s); "
                         "drawing them red\n",
                         prog, what.c_str(), k, links.c_str());
    }
}

bool build_pipeline_setup(const char *prog, Options &o, PipelineSetup *setup, std::string *err)
{
    setup->robot = tars::kin::RobotModel::puma560();
    if (!o.robot_file.empty()) {
        auto loaded = tars::kin::load_robot_file(o.robot_file, err);
        if (!loaded)
            return false;
        setup->robot = *loaded;
    }
    const tars::kin::RobotModel &robot = setup->robot;
    if (o.overlay.phantom) {
        // Said once, loudly, and then drawn as given: the operator must see
        // the pose they asked for, not a clamped one that looks reachable.
        auto out = joints_out_of_limits(robot, *o.overlay.phantom);
        for (int i = 0; i < 6; i++) {
            if (out[static_cast<size_t>(i)])
                std::fprintf(stderr,
                             "%s: warning: --phantom q%d = %.4f rad (%.1f deg) is "
                             "outside %s's limits [%.1f, %.1f] deg; drawing that link red\n",
                             prog, i + 1, (*o.overlay.phantom)[i],
                             (*o.overlay.phantom)[i] * 180 / M_PI, robot.name().c_str(),
                             robot.limits(i).min * 180 / M_PI, robot.limits(i).max * 180 / M_PI);
        }
    }
    if (!o.scene_file.empty() &&
        !tars::render::load_scene_file(o.scene_file, &o.overlay.scene, err)) {
        *err = "--scene " + *err;
        return false;
    }
    setup->overlay = o.overlay;
    setup->rectify = o.rectify;
    setup->depth = o.depth;
    setup->layout = o.layout;
    setup->hud = o.hud;
    if (!tars::render::load_camera(o.left_camera, o.left_pose, &setup->cam[0], err) ||
        !tars::render::load_camera(o.right_camera, o.right_pose, &setup->cam[1], err))
        return false;
    // The live registration error's marker: flange_marker.yaml beside the
    // left pose (tars-calib register writes it there), else the lab's mount.
    if (o.registration == Options::Registration::Off)
        return true;
    tars::calib::FlangeMarker marker;
    if (!load_registration_marker(o.left_pose, &marker, err))
        return false;
    setup->marker = marker;
    // Off the pipeline's thread unless every pair is asked for: in line the
    // marker search delayed every headless pair (capture -> composited p50
    // 68 ms against 27 ms, 21 against 30 pairs/s; bench_client).
    setup->registration_async = o.registration == Options::Registration::Newest;
    return true;
}

} // namespace tars::client
