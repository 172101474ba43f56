// tars-calib register: survey (where are the cameras?), then N planned
// stops with the marker in view of both, then the solve
// (register_solve.hpp) and the pose files.
#include "calib/cmd.hpp"

#include "calib/calib_files.hpp"
#include "calib/cli_args.hpp"
#include "calib/register_capture.hpp"
#include "calib/register_plan.hpp"
#include "calib/register_solve.hpp"
#include "kin/forward.hpp"
#include "lcm_url.hpp"
#include "plan_net.hpp"
#include "render/camera_model.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <pthread.h>
#include <sched.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

namespace tars::calib
{

namespace
{

void usage(FILE *f)
{
    std::fprintf(
        f,
        "usage: tars-calib register --lcm URL --intrinsics DIR --key FILE --out DIR [--poses N]\n"
        "                           [--toward X,Y,Z] [--centre X,Y,Z] [--spread DX,DY,DZ]\n"
        "                           [--max-tilt DEG] [--max-roll DEG] [--seed S] [--timeout S]\n"
        "  Finds the robot base in each camera from the chessboard marker on the gripper\n"
        "  (docs/calibration.md). The arm is moved by signed plans (tars-server --key):\n"
        "  first a survey at --centre (default 0.45,0,0.75 m) turning the marker to 8\n"
        "  directions, to find the cameras (skipped with --toward, a base-frame point near\n"
        "  the cameras); then N stops (default 15) with the marker in view of both\n"
        "  cameras, up to --spread (0.2,0.2,0.15 m) from the centre, tilted up to\n"
        "  --max-tilt (25) and rolled up to --max-roll (60) deg.\n"
        "  --timeout S (default 30, 1..3600) bounds only the wait for the first\n"
        "  TARS_JOINT_STATE and the first TARS_STEREO frame (a lab still starting up).\n"
        "  DIR holds left.yaml and right.yaml (camera_info). Writes OUT/left_pose.yaml,\n"
        "  right_pose.yaml (T_camera_base), flange_marker.yaml (T_flange_marker) and\n"
        "  report.json with px and mm residuals; nothing when the solve fails.\n"
        "  Exit: 0 done, 1 runtime failure (no state/frames, plan rejected or not\n"
        "  completed, marker not found, ill-conditioned poses), 2 usage or file error\n"
        "  or planned poses that cannot turn the marker enough (before any motion),\n"
        "  130 interrupted (STOP sent).\n");
}

bool parse_vec3(const std::string &opt, const std::string &v, Eigen::Vector3d *out)
{
    double a, b, c;
    char extra;
    if (std::sscanf(v.c_str(), "%lf,%lf,%lf%c", &a, &b, &c, &extra) != 3 ||
        !std::isfinite(a + b + c)) {
        std::fprintf(stderr, "tars-calib: %s '%s': want X,Y,Z in metres\n", opt.c_str(), v.c_str());
        return false;
    }
    *out = Eigen::Vector3d(a, b, c);
    return true;
}

bool load_cam(const std::string &path, RegCamera *c, std::string *err)
{
    render::CameraModel m;
    if (!render::load_camera_info(path, &m, err))
        return false;
    c->K = m.K;
    c->dist = m.dist;
    c->width = m.width;
    c->height = m.height;
    return true;
}

// Sends the plan on its own thread (heartbeats) while this one captures.
struct PlanRun {
    std::atomic<bool> done{false};
    std::atomic<bool> realtime{false};
    int rc = -1;
    std::thread th;
    void start(const plan::PlanSendOptions &o, plan_t *p)
    {
        th = std::thread([this, o, p] {
            // The heartbeats keep the plan alive (the server stops it after
            // 200 ms without one): above the capture's decoding and, when
            // allowed, above the machine's other work. In the filmed lab at
            // load 5 this thread was once starved for 218 ms.
            sched_param sp{};
            sp.sched_priority = 10;
            realtime = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
            rc = plan::send_plan(o, p);
            done = true;
        });
    }
    int join()
    {
        if (th.joinable())
            th.join();
        return rc;
    }
};

// The marker's corners at one stop: detected in each frame held there and
// averaged (the sensor noise averages out; the arm did not move).
RegObservation observe(const StopFrames &sf, const kin::RobotModel &robot, const FlangeMarker &m,
                       int index)
{
    RegObservation o;
    o.label = "pose " + std::to_string(index + 1);
    kin::JointVector q = kin::JointVector::Zero();
    for (const auto &qi : sf.q)
        q += qi;
    if (!sf.q.empty())
        q /= double(sf.q.size());
    for (int j = 0; j < 6; ++j)
        o.q[size_t(j)] = q[j];
    o.T_base_flange = kin::flange_pose(robot, q);
    for (int e = 0; e < 2; ++e) {
        std::vector<cv::Point2f> sum;
        int n = 0;
        for (const cv::Mat &g : sf.grey[e]) {
            std::vector<cv::Point2f> c;
            if (!detect_flange_marker(g, m, &c))
                continue;
            if (sum.empty())
                sum.assign(c.size(), cv::Point2f(0, 0));
            for (size_t i = 0; i < c.size(); ++i)
                sum[i] += c[i];
            ++n;
        }
        if (n) {
            for (auto &p : sum)
                p *= 1.0f / n;
            o.corners[e] = sum;
            o.seen[e] = true;
        }
    }
    return o;
}

std::string q_text(const std::array<double, 6> &q)
{
    char b[160];
    std::snprintf(b, sizeof b, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f", q[0], q[1], q[2], q[3], q[4], q[5]);
    return b;
}

std::string report_json(const std::vector<RegObservation> &obs, const RegResult &r,
                        const RotationSpread sp[2])
{
    char b[640];
    std::string j = "{\n";
    std::snprintf(b, sizeof b,
                  "  \"rms_px\": {\"left\": %.4f, \"right\": %.4f},\n"
                  "  \"mean_mm\": {\"left\": %.4f, \"right\": %.4f},\n"
                  "  \"max_mm\": {\"left\": %.4f, \"right\": %.4f},\n"
                  "  \"rotation_spread_deg\": {\"left\": [%.2f, %.2f, %.2f], \"right\": [%.2f, "
                  "%.2f, %.2f]},\n  \"iterations\": %d,\n",
                  r.rms_px[0], r.rms_px[1], r.mean_mm[0], r.mean_mm[1], r.max_mm[0], r.max_mm[1],
                  sp[0].deg[0], sp[0].deg[1], sp[0].deg[2], sp[1].deg[0], sp[1].deg[1],
                  sp[1].deg[2], r.iterations);
    j += b;
    j += "  \"notes\": [";
    for (size_t i = 0; i < r.notes.size(); ++i)
        j += (i ? ", " : "") + json_str(r.notes[i]);
    j += "],\n";
    j += "  \"poses\": [\n";
    for (size_t i = 0; i < obs.size(); ++i) {
        std::snprintf(b, sizeof b,
                      "    {\"label\": %s, \"q\": [%s], \"seen\": [%s, %s], \"px\": [%.4f, %.4f], "
                      "\"mm\": [%.4f, %.4f]}%s\n",
                      json_str(obs[i].label).c_str(), q_text(obs[i].q).c_str(),
                      obs[i].seen[0] ? "true" : "false", obs[i].seen[1] ? "true" : "false",
                      r.per_pose[i].px[0], r.per_pose[i].px[1], r.per_pose[i].mm[0],
                      r.per_pose[i].mm[1], i + 1 < obs.size() ? "," : "");
        j += b;
    }
    return j + "  ]\n}\n";
}

} // namespace

int cmd_register(int argc, char **argv)
{
    std::string url, intr, key, out, v;
    int poses = 15;
    double timeout_s = 30.0;
    bool have_toward = false;
    Eigen::Vector3d toward;
    PlanOptions po;
    for (int i = 0; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            usage(stdout);
            return 0;
        }
        if (a != "--lcm" && a != "--intrinsics" && a != "--key" && a != "--out" && a != "--poses" &&
            a != "--toward" && a != "--centre" && a != "--spread" && a != "--max-tilt" &&
            a != "--max-roll" && a != "--seed" && a != "--timeout") {
            std::fprintf(stderr, "tars-calib: register: unknown argument '%s' (see --help)\n",
                         a.c_str());
            return 2;
        }
        if (!take_value(argc, argv, i, &v))
            return 2;
        int seed = 0;
        bool ok = true;
        if (a == "--lcm")
            url = v;
        else if (a == "--intrinsics")
            intr = v;
        else if (a == "--key")
            key = v;
        else if (a == "--out")
            out = v;
        else if (a == "--poses")
            ok = parse_int(a, v, kMinPosesPerEye, 100, &poses);
        else if (a == "--toward")
            ok = have_toward = parse_vec3(a, v, &toward);
        else if (a == "--centre")
            ok = parse_vec3(a, v, &po.centre);
        else if (a == "--spread")
            ok = parse_vec3(a, v, &po.spread) && po.spread.minCoeff() >= 0;
        else if (a == "--max-tilt")
            ok = parse_double(a, v, 0, 45, &po.max_tilt_deg);
        else if (a == "--max-roll")
            ok = parse_double(a, v, 0, 90, &po.max_roll_deg);
        else if (a == "--timeout")
            ok = parse_double(a, v, 1, 3600, &timeout_s);
        else if ((ok = parse_int(a, v, 0, 1 << 30, &seed)))
            po.seed = unsigned(seed);
        if (!ok)
            return 2;
    }
    const char *missing = url.empty()    ? "--lcm URL"
                          : intr.empty() ? "--intrinsics DIR"
                          : key.empty()  ? "--key FILE"
                          : out.empty()  ? "--out DIR"
                                         : nullptr;
    if (missing) {
        std::fprintf(stderr, "tars-calib: register: %s is required (see --help)\n", missing);
        return 2;
    }
    std::string err, warn;
    RegCamera cams[2];
    if (!load_cam(intr + "/left.yaml", &cams[0], &err) ||
        !load_cam(intr + "/right.yaml", &cams[1], &err)) {
        std::fprintf(stderr, "tars-calib: --intrinsics: %s\n", err.c_str());
        return 2;
    }
    if (!std::ifstream(key)) {
        std::fprintf(stderr, "tars-calib: --key %s: cannot read\n", key.c_str());
        return 2;
    }
    if (!client::check_lcm_url(url, 2 * cams[0].width * cams[0].height * 3, &warn, &err)) {
        std::fprintf(stderr, "tars-calib: --lcm %s: %s\n", url.c_str(), err.c_str());
        return 2;
    }
    if (!warn.empty())
        std::fprintf(stderr, "tars-calib: %s\n", warn.c_str());
    lcm::LCM lcm(url);
    if (!lcm.good()) {
        std::fprintf(stderr, "tars-calib: --lcm %s: cannot open\n", url.c_str());
        return 2;
    }
    RegCapture cap(&lcm);
    kin::JointVector q0;
    if (!cap.joint_state(timeout_s, &q0)) {
        std::fprintf(stderr,
                     "tars-calib: no TARS_JOINT_STATE on %s within %g s (--timeout; is "
                     "tars-server running?)\n",
                     url.c_str(), timeout_s);
        return 1;
    }
    cv::Size size;
    if (!cap.frame_size(timeout_s, &size, &err)) {
        std::fprintf(stderr, "tars-calib: %s on %s\n", err.c_str(), url.c_str());
        return 1;
    }
    for (int e = 0; e < 2; ++e)
        if (size.width != cams[e].width || size.height != cams[e].height) {
            std::fprintf(stderr,
                         "tars-calib: --intrinsics %s/%s.yaml is for %dx%d images, the "
                         "cameras send %dx%d\n",
                         intr.c_str(), e ? "right" : "left", cams[e].width, cams[e].height,
                         size.width, size.height);
            return 2;
        }
    const kin::RobotModel robot = kin::RobotModel::puma560();
    const FlangeMarker marker = default_flange_marker();
    plan::PlanSendOptions so;
    so.key_file = key;
    so.url = url;
    so.sender = "tars-calib";
    std::atomic<bool> never{false};

    auto run = [&](PlannedPoses &pp, int per_stop, const char *what,
                   std::vector<RegObservation> *obs) -> int {
        std::printf("tars-calib: %s: %zu stops, %.1f s of motion\n", what, pp.q.size(),
                    plan_duration(pp.plan.get()));
        std::fflush(stdout);
        PlanRun pr;
        pr.start(so, pp.plan.get());
        std::vector<StopFrames> sf = cap.collect(pp.q, per_stop, pr.done, never);
        int rc = pr.join();
        if (rc != 0) {
            std::fprintf(stderr, "tars-calib: %s: the plan did not complete (tars-plan exit %d)\n",
                         what, rc);
            return rc == 130 ? 130 : 1;
        }
        for (size_t i = 0; i < sf.size(); ++i) {
            RegObservation o = observe(sf[i], robot, marker, int(i));
            std::printf("tars-calib: %s %s: %zu frames, marker %s / %s\n", what, o.label.c_str(),
                        sf[i].q.size(), o.seen[0] ? "left" : "-", o.seen[1] ? "right" : "-");
            obs->push_back(o);
        }
        std::fflush(stdout);
        return 0;
    };

    Eigen::Isometry3d est[2];
    if (!have_toward) {
        PlannedPoses sv;
        if (!plan_survey(robot, q0, marker, po, &sv, &err)) {
            std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
            return 1;
        }
        std::vector<RegObservation> so_obs;
        if (int rc = run(sv, 1, "survey", &so_obs))
            return rc;
        // Each view the survey has of the marker gives a rough pose of the
        // camera (solvePnP with the nominal mount); one view can be far
        // off (in one filmed-lab run the biggest view put the left camera
        // 1 m from where it was), so each eye takes the view whose camera
        // centre is nearest all the others' (the medoid).
        for (int e = 0; e < 2; ++e) {
            std::vector<cv::Point3f> objp;
            for (int i = 0; i < marker.board.corner_count(); ++i)
                objp.push_back(marker.board.corner(i));
            cv::Mat K(3, 3, CV_64F), D(1, 5, CV_64F);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c)
                    K.at<double>(r, c) = cams[e].K(r, c);
            for (int k = 0; k < 5; ++k)
                D.at<double>(k) = cams[e].dist[size_t(k)];
            std::vector<Eigen::Isometry3d> cand;
            for (const RegObservation &o : so_obs) {
                if (!o.seen[e])
                    continue;
                cv::Mat rvec, tvec, R;
                if (!cv::solvePnP(objp, o.corners[e], K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE))
                    continue;
                cv::solvePnPRefineLM(objp, o.corners[e], K, D, rvec, tvec);
                cv::Rodrigues(rvec, R);
                cand.push_back(to_isometry(R, tvec) *
                               (o.T_base_flange * marker.T_flange_marker).inverse());
            }
            if (cand.empty()) {
                std::fprintf(stderr,
                             "tars-calib: survey: no pose showed the marker to the %s camera; "
                             "move --centre into its view or give --toward\n",
                             e ? "right" : "left");
                return 1;
            }
            double best = 1e300;
            for (const Eigen::Isometry3d &a : cand) {
                double sum = 0;
                for (const Eigen::Isometry3d &b : cand)
                    sum += (a.inverse().translation() - b.inverse().translation()).norm();
                if (sum < best)
                    best = sum, est[e] = a;
            }
        }
    } else {
        // Only a direction is known: cameras at `toward`, looking at the centre.
        for (int e = 0; e < 2; ++e) {
            Eigen::Isometry3d T =
                facing_pose(marker, toward, po.centre, 0, Eigen::Vector3d::UnitX(), 0);
            est[e] = (T * marker.T_flange_marker).inverse();
        }
    }
    for (int e = 0; e < 2; ++e) {
        Eigen::Vector3d c = est[e].inverse().translation();
        std::printf("tars-calib: %s camera near [%.2f %.2f %.2f] m (base frame)\n",
                    e ? "right" : "left", c.x(), c.y(), c.z());
    }
    PlannedPoses mp;
    if (!plan_registration(robot, q0, marker, cams, est, poses, po, &mp, &err)) {
        std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
        return 1;
    }
    {
        // The planned stops must turn the flange enough for the solve, or
        // the arm would be moved through them for nothing.
        std::vector<RegObservation> planned(mp.q.size());
        for (size_t i = 0; i < mp.q.size(); ++i) {
            planned[i].T_base_flange = kin::flange_pose(robot, mp.q[i]);
            planned[i].seen[0] = planned[i].seen[1] = true;
        }
        if (!rotation_spread_ok(planned, -1, "planned", &err)) {
            std::fprintf(stderr,
                         "tars-calib: %s (raise --max-tilt or --max-roll); the arm was not moved "
                         "through them, nothing written to %s\n",
                         err.c_str(), out.c_str());
            return 2;
        }
    }
    std::vector<RegObservation> obs;
    if (int rc = run(mp, 3, "register", &obs))
        return rc;
    RegResult r;
    if (!solve_registration(obs, cams, marker, &r, &err)) {
        std::fprintf(stderr, "tars-calib: %s; nothing written to %s\n", err.c_str(), out.c_str());
        return 1;
    }
    for (const std::string &n : r.notes)
        std::printf("tars-calib: %s\n", n.c_str());
    RotationSpread sp[2] = {rotation_spread(obs, 0), rotation_spread(obs, 1)};
    std::printf("tars-calib: rotation spread %.1f, %.1f, %.1f deg (left), %.1f, %.1f, %.1f deg "
                "(right)\n",
                sp[0].deg[0], sp[0].deg[1], sp[0].deg[2], sp[1].deg[0], sp[1].deg[1], sp[1].deg[2]);
    OutputDir od(out);
    const char *side[2] = {"left", "right"};
    for (int e = 0; e < 2; ++e) {
        Eigen::Vector3d c = r.T_camera_base[e].inverse().translation();
        char cm[400];
        std::snprintf(cm, sizeof cm,
                      "tars-calib register: the robot base frame in the %s camera's frame\n"
                      "(OpenCV camera axes: x right, y down, z forward; metres).\n"
                      "Camera centre in the base frame: [%.4f, %.4f, %.4f]; %zu poses,\n"
                      "reprojection RMS %.3f px, marker corners %.3f mm mean.",
                      side[e], c.x(), c.y(), c.z(), obs.size(), r.rms_px[e], r.mean_mm[e]);
        if (!od.add(std::string(side[e]) + "_pose.yaml",
                    transform_yaml("T_camera_base", r.T_camera_base[e], cm), &err)) {
            std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
            return 1;
        }
    }
    if (!od.add("flange_marker.yaml",
                transform_yaml("T_flange_marker", r.T_flange_marker,
                               "tars-calib register: the marker board frame in the flange frame\n"
                               "(board: " +
                                   marker.board.describe() + ")"),
                &err) ||
        !od.add("report.json", report_json(obs, r, sp), &err) || !od.commit(&err)) {
        std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
        return 1;
    }
    std::printf("tars-calib: wrote %s/left_pose.yaml, right_pose.yaml, flange_marker.yaml, "
                "report.json: RMS %.3f / %.3f px, %.3f / %.3f mm (left / right)\n",
                out.c_str(), r.rms_px[0], r.rms_px[1], r.mean_mm[0], r.mean_mm[1]);
    return 0;
}

} // namespace tars::calib
