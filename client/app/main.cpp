// tars-client: the operator's side. This version runs headless: it receives
// TARS_STEREO, draws the PUMA at the joint state carried with each pair (and
// optionally a fixed phantom and scene objects) into both images, adds the
// HUD, packs the pair into a stereo layout and writes it as PNG files.
#include <getopt.h>
#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "frame_decode.hpp"
#include "frame_rx.hpp"
#include "tars_time.h"
#include "lcm_url.hpp"
#include "pair_log.hpp"
#include "registration_hook.hpp" // live registration error (client/calib)
#include "plan_ghost.hpp"
#include "rectify.hpp"
#include "render/hud.hpp"
#include "render/layout.hpp"
#include "render/scene_file.hpp"
#include "stereo_overlay.hpp"
#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace
{

const char *prog = "tars-client";
std::atomic<bool> g_stop{false};

void on_signal(int)
{
    g_stop = true;
}

struct Options {
    bool headless = false;
    std::string lcm_url;
    std::string calib_dir;
    std::string left_camera, right_camera, left_pose, right_pose;
    std::string robot_file;
    std::string out_dir = "tars-client-out";
    long count = 0; // 0 = until stopped
    long every = 1;
    bool save_raw = false;
    double timeout_s = 10.0;
    double duration_s = 0; // 0 = no limit
    tars::client::OverlayOptions overlay;
    tars::render::Layout layout = tars::render::Layout::Separate;
    bool hud = true;
    std::string scene_file;
    std::string plan_file;
    bool rectify = false;
};

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: %s --headless [--lcm URL] (--calib DIR | --left-camera CAM.yaml\n"
        "       --left-pose POSE.yaml --right-camera CAM.yaml --right-pose POSE.yaml)\n"
        "       [--robot FILE] [--out DIR] [--count N] [--every K] [--timeout S] [--duration S]\n"
        "       [--segments N] [--mode solid|wire] [--gl osmesa|egl|auto] [--save-raw] [--scene "
        "SCENE.yaml]\n"
        "       [--phantom q1,...,q6] [--plan PLAN.yaml] [--rectify] [--layout L]\n"
        "       [--hud | --no-hud]\n"
        "\n"
        "Receives stereo pairs on TARS_STEREO, draws the arm at the joint state sampled\n"
        "at each pair's capture time into both images, and writes them as\n"
        "DIR/pair_NNNNNN_left.png and _right.png (only --headless exists so far).\n"
        "  --calib DIR     DIR/left.yaml, DIR/right.yaml (ROS camera_info) and\n"
        "                  DIR/left_pose.yaml, DIR/right_pose.yaml (T_camera_base)\n"
        "  --count N       exit 0 after writing N pairs (default: run until SIGINT)\n"
        "  --every K       write every K-th rendered pair (default 1)\n"
        "  --timeout S     exit 1 if no pair arrives for S seconds (default 10)\n"
        "  --duration S    exit 0 after S seconds (with --count: whichever comes first)\n"
        "  --gl BACKEND    osmesa (default), egl (surfaceless: Mesa, or a GPU) or auto\n"
        "  --segments N    cylinder segments, 3..256 (default 50)\n"
        "  --save-raw      also write the received video as pair_NNNNNN_left_raw.png ...\n"
        "                  (always separate eyes, without overlay or HUD)\n"
        "  --scene FILE    scene objects (render::load_scene_file format), drawn green\n"
        "  --phantom Q     a fixed phantom at six comma-separated joint angles (rad),\n"
        "                  drawn orange besides the actual arm (blue); without it the\n"
        "                  phantom follows the actual arm. Never clamped: links whose\n"
        "                  joint is outside its limits are drawn red\n"
        "  --plan FILE     a plan file (tars-plan's format): its waypoints drawn as faint\n"
        "                  wireframe ghost arms and the flange's path along the server's\n"
        "                  exact interpolation (plan_sample) as a magenta trail\n"
        "  --rectify       undistort the video (same K) and draw the overlay without\n"
        "                  distortion, instead of distorting the overlay onto raw video\n"
        "  --layout L      separate (default): _left.png and _right.png; or one\n"
        "                  pair_NNNNNN_L.png with L = side-by-side (L|R), above-below\n"
        "                  (L on top, sync-doubling), interlaced (even rows L, odd R)\n"
        "                  or anaglyph (red = left, green/blue = right)\n"
        "  --hud, --no-hud joint values, mode, data age, pair id and link state in a box\n"
        "                  at the top-left of each eye (default on)\n"
        "DIR/pairs.csv gets one line per rendered pair: its id, stage timestamps (us),\n"
        "the joint state drawn, and png=1 when its PNG files were written.\n"
        "LCM URLs for stereo video need a receive buffer, e.g.\n"
        "  udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n",
        prog);
}

bool parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

// "q1,...,q6" in radians, exactly six finite numbers.
bool parse_joints(const char *s, tars::kin::JointVector *q, std::string *why)
{
    int n = 0;
    const char *p = s;
    while (true) {
        char *end;
        errno = 0;
        double v = std::strtod(p, &end);
        if (end == p || errno || !std::isfinite(v) || (*end != ',' && *end != '\0')) {
            *why = std::string("'") + s + "': q" + std::to_string(n + 1) +
                   " is not a finite number (want six comma-separated angles in rad)";
            return false;
        }
        if (n == 6) {
            *why = std::string("'") + s + "': more than six joint angles";
            return false;
        }
        (*q)[n++] = v;
        if (*end == '\0')
            break;
        p = end + 1;
    }
    if (n != 6) {
        *why = std::string("'") + s + "': " + std::to_string(n) + " joint angles, want six";
        return false;
    }
    return true;
}

int parse_args(int argc, char **argv, Options *o)
{
    enum {
        HEADLESS = 1000,
        LCM,
        CALIB,
        LCAM,
        RCAM,
        LPOSE,
        RPOSE,
        ROBOT,
        OUT,
        COUNT,
        EVERY,
        TIMEOUT,
        DURATION,
        GL,
        SEGMENTS,
        MODE,
        SAVE_RAW,
        SCENE,
        PHANTOM,
        LAYOUT,
        HUD,
        NO_HUD,
        PLAN,
        RECTIFY,
        HELP
    };
    static const option opts[] = {{"headless", no_argument, nullptr, HEADLESS},
                                  {"lcm", required_argument, nullptr, LCM},
                                  {"calib", required_argument, nullptr, CALIB},
                                  {"left-camera", required_argument, nullptr, LCAM},
                                  {"right-camera", required_argument, nullptr, RCAM},
                                  {"left-pose", required_argument, nullptr, LPOSE},
                                  {"right-pose", required_argument, nullptr, RPOSE},
                                  {"robot", required_argument, nullptr, ROBOT},
                                  {"out", required_argument, nullptr, OUT},
                                  {"count", required_argument, nullptr, COUNT},
                                  {"every", required_argument, nullptr, EVERY},
                                  {"timeout", required_argument, nullptr, TIMEOUT},
                                  {"duration", required_argument, nullptr, DURATION},
                                  {"gl", required_argument, nullptr, GL},
                                  {"segments", required_argument, nullptr, SEGMENTS},
                                  {"mode", required_argument, nullptr, MODE},
                                  {"save-raw", no_argument, nullptr, SAVE_RAW},
                                  {"scene", required_argument, nullptr, SCENE},
                                  {"phantom", required_argument, nullptr, PHANTOM},
                                  {"plan", required_argument, nullptr, PLAN},
                                  {"rectify", no_argument, nullptr, RECTIFY},
                                  {"layout", required_argument, nullptr, LAYOUT},
                                  {"hud", no_argument, nullptr, HUD},
                                  {"no-hud", no_argument, nullptr, NO_HUD},
                                  {"help", no_argument, nullptr, HELP},
                                  {nullptr, 0, nullptr, 0}};
    int c;
    long v;
    while ((c = getopt_long(argc, argv, "", opts, nullptr)) != -1) {
        switch (c) {
        case HEADLESS:
            o->headless = true;
            break;
        case LCM:
            o->lcm_url = optarg;
            break;
        case CALIB:
            o->calib_dir = optarg;
            break;
        case LCAM:
            o->left_camera = optarg;
            break;
        case RCAM:
            o->right_camera = optarg;
            break;
        case LPOSE:
            o->left_pose = optarg;
            break;
        case RPOSE:
            o->right_pose = optarg;
            break;
        case ROBOT:
            o->robot_file = optarg;
            break;
        case OUT:
            o->out_dir = optarg;
            break;
        case COUNT:
            if (!parse_long(optarg, 1, 1000000000, &o->count)) {
                std::fprintf(stderr, "%s: --count: '%s' is not a positive number\n", prog, optarg);
                return 2;
            }
            break;
        case EVERY:
            if (!parse_long(optarg, 1, 1000000, &o->every)) {
                std::fprintf(stderr, "%s: --every: '%s' is not a positive number\n", prog, optarg);
                return 2;
            }
            break;
        case GL:
            if (std::strcmp(optarg, "osmesa") && std::strcmp(optarg, "egl") &&
                std::strcmp(optarg, "auto")) {
                std::fprintf(stderr, "%s: --gl: '%s' is not osmesa, egl or auto\n", prog, optarg);
                return 2;
            }
            o->overlay.gl = optarg;
            break;
        case DURATION: {
            char *end;
            o->duration_s = std::strtod(optarg, &end);
            if (end == optarg || *end || !(o->duration_s > 0) || o->duration_s > 1e7) {
                std::fprintf(stderr, "%s: --duration: '%s' is not a time in seconds\n", prog,
                             optarg);
                return 2;
            }
            break;
        }
        case TIMEOUT: {
            char *end;
            o->timeout_s = std::strtod(optarg, &end);
            if (end == optarg || *end || !(o->timeout_s > 0) || o->timeout_s > 1e6) {
                std::fprintf(stderr, "%s: --timeout: '%s' is not a time in seconds\n", prog,
                             optarg);
                return 2;
            }
            break;
        }
        case SEGMENTS:
            if (!parse_long(optarg, 3, 256, &v)) {
                std::fprintf(stderr, "%s: --segments: '%s' is not 3..256\n", prog, optarg);
                return 2;
            }
            o->overlay.segments = static_cast<int>(v);
            break;
        case MODE:
            if (!std::strcmp(optarg, "solid") || !std::strcmp(optarg, "wire")) {
                o->overlay.wireframe = optarg[0] == 'w';
            } else {
                std::fprintf(stderr, "%s: --mode: '%s' is not solid or wire\n", prog, optarg);
                return 2;
            }
            break;
        case SAVE_RAW:
            o->save_raw = true;
            break;
        case SCENE:
            o->scene_file = optarg;
            break;
        case PLAN:
            o->plan_file = optarg;
            break;
        case RECTIFY:
            o->rectify = true;
            break;
        case PHANTOM: {
            tars::kin::JointVector q;
            std::string why;
            if (!parse_joints(optarg, &q, &why)) {
                std::fprintf(stderr, "%s: --phantom: %s\n", prog, why.c_str());
                return 2;
            }
            o->overlay.phantom = q;
            break;
        }
        case LAYOUT:
            if (!tars::render::parse_layout(optarg, &o->layout)) {
                std::fprintf(stderr,
                             "%s: --layout: '%s' is not separate, side-by-side, "
                             "above-below, interlaced or anaglyph\n",
                             prog, optarg);
                return 2;
            }
            break;
        case HUD:
            o->hud = true;
            break;
        case NO_HUD:
            o->hud = false;
            break;
        case HELP:
            usage(stdout);
            std::exit(0);
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (!o->headless) {
        std::fprintf(stderr,
                     "%s: the windowed client is not built yet; run with --headless "
                     "(writes composited PNG pairs)\n",
                     prog);
        return 2;
    }
    if (!o->calib_dir.empty()) {
        auto in = [&](std::string *f, const char *name) {
            if (f->empty())
                *f = o->calib_dir + "/" + name;
        };
        in(&o->left_camera, "left.yaml");
        in(&o->right_camera, "right.yaml");
        in(&o->left_pose, "left_pose.yaml");
        in(&o->right_pose, "right_pose.yaml");
    }
    const char *missing = o->left_camera.empty()    ? "--left-camera"
                          : o->right_camera.empty() ? "--right-camera"
                          : o->left_pose.empty()    ? "--left-pose"
                          : o->right_pose.empty()   ? "--right-pose"
                                                    : nullptr;
    if (missing) {
        std::fprintf(stderr, "%s: no calibration: give --calib DIR or %s\n", prog, missing);
        return 2;
    }
    return 0;
}

// PNG written to a temporary name and renamed: a reader never sees half a file.
bool write_png(const std::string &path, const cv::Mat &bgr, std::string *err)
{
    std::string tmp = path + ".tmp.png";
    bool ok = false;
    try {
        ok = cv::imwrite(tmp, bgr);
    } catch (const cv::Exception &e) {
        *err = path + ": " + e.what();
        return false;
    }
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write (" + std::strerror(errno) + ")";
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

tars::render::HudLink hud_link(int8_t link_state)
{
    switch (link_state) {
    case tars::joint_state_t::LINK_CONNECTING:
        return tars::render::HudLink::Connecting;
    case tars::joint_state_t::LINK_OK:
        return tars::render::HudLink::Ok;
    case tars::joint_state_t::LINK_FAULT:
        return tars::render::HudLink::Fault;
    default:
        return tars::render::HudLink::Unknown;
    }
}

// What the HUD says for one pair; js is the joint state drawn (may be null).
tars::render::HudState hud_state(const tars::kin::RobotModel &robot,
                                 const tars::client::OverlayOptions &ov,
                                 const tars::joint_state_t *js, int64_t pair_id, double age_ms)
{
    tars::render::HudState s;
    s.pair_id = pair_id;
    s.age_ms = age_ms;
    if (js) {
        tars::kin::JointVector q;
        for (int i = 0; i < 6; i++)
            q[i] = s.actual_q[static_cast<size_t>(i)] = js->q[i];
        s.have_joints = true;
        s.actual_out = tars::client::joints_out_of_limits(robot, q);
        s.link = hud_link(js->link_state);
        s.enabled = js->flags & tars::joint_state_t::FLAG_ENABLED;
        s.estop = js->flags & tars::joint_state_t::FLAG_ESTOP;
    }
    if (ov.phantom) {
        s.phantom_fixed = true;
        for (int i = 0; i < 6; i++)
            s.phantom_q[static_cast<size_t>(i)] = (*ov.phantom)[i];
        s.phantom_out = tars::client::joints_out_of_limits(robot, *ov.phantom);
    }
    return s;
}

} // namespace

int main(int argc, char **argv)
{
    Options o;
    if (int rc = parse_args(argc, argv, &o))
        return rc;

    std::string err;
    tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    if (!o.robot_file.empty()) {
        auto loaded = tars::kin::load_robot_file(o.robot_file, &err);
        if (!loaded) {
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            return 1;
        }
        robot = *loaded;
    }
    if (o.overlay.phantom) {
        // Said once, loudly, and then drawn as given: the operator must see
        // the pose they asked for, not a clamped one that looks reachable.
        auto out = tars::client::joints_out_of_limits(robot, *o.overlay.phantom);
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
        !tars::render::load_scene_file(o.scene_file, &o.overlay.scene, &err)) {
        std::fprintf(stderr, "%s: --scene %s\n", prog, err.c_str());
        return 1;
    }
    if (!o.plan_file.empty()) {
        tars::client::PlanGhost ghost;
        if (!tars::client::load_plan_ghost(o.plan_file, robot, {}, &ghost, &err)) {
            std::fprintf(stderr, "%s: --plan %s\n", prog, err.c_str());
            return 1;
        }
        // Waypoints whose arm would hit the scene or itself: those links red.
        tars::kin::CollisionChecker cc(robot, o.overlay.collision);
        tars::client::highlight_ghost_collisions(cc, robot, o.overlay.scene, &ghost);
        for (size_t k = 0; k < ghost.waypoint_collision.size(); ++k) {
            const auto &r = ghost.waypoint_collision[k];
            std::string links;
            for (int i = 1; i < 8; ++i)
                if (r.hit[static_cast<size_t>(i)])
                    links += (links.empty() ? "" : ",") +
                             (i == 7 ? std::string("gripper") : std::to_string(i));
            if (!links.empty())
                std::fprintf(stderr,
                             "%s: warning: --plan %s: waypoints[%zu] collides (links %s); "
                             "drawing them red\n",
                             prog, o.plan_file.c_str(), k, links.c_str());
        }
        o.overlay.plan_ghosts = std::move(ghost.ghosts);
        o.overlay.plan_ghosts_hot = std::move(ghost.ghosts_hot);
        o.overlay.plan_trail = std::move(ghost.trail);
    }
    tars::render::CameraModel cam[2];
    if (!tars::render::load_camera(o.left_camera, o.left_pose, &cam[0], &err) ||
        !tars::render::load_camera(o.right_camera, o.right_pose, &cam[1], &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    // --rectify: the overlay is drawn for the undistorted cameras and each
    // frame is undistorted to match (rectify.hpp).
    tars::client::Rectifier rect[2];
    if (o.rectify) {
        for (int e = 0; e < 2; e++) {
            if (!tars::client::make_rectifier(cam[e], &rect[e], &err)) {
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
                return 1;
            }
            cam[e] = rect[e].rectified;
        }
    }
    auto overlay = tars::client::StereoOverlay::create(robot, cam[0], cam[1], o.overlay, &err);
    if (!overlay) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    // Live registration error: the flange marker against the joint state.
    tars::calib::FlangeMarker reg_marker;
    if (!tars::client::load_registration_marker(o.left_pose, &reg_marker, &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    const tars::calib::RegistrationMonitor reg_monitor(robot, cam[0], cam[1], reg_marker);
    tars::calib::RegistrationError reg;
    double reg_px[2];

    std::string warning;
    if (!tars::client::check_lcm_url(o.lcm_url, 2 * 640 * 480 * 3, &warning, &err)) {
        std::fprintf(stderr, "%s: --lcm %s\n", prog, err.c_str());
        return 2;
    }
    if (!warning.empty())
        std::fprintf(stderr, "%s: warning: %s\n", prog, warning.c_str());
    lcm::LCM lcm(o.lcm_url);
    if (!lcm.good()) {
        std::fprintf(stderr, "%s: --lcm '%s': cannot open this LCM URL\n", prog, o.lcm_url.c_str());
        return 2;
    }
    // Only now, with every input checked, touch the output folder.
    if (mkdir(o.out_dir.c_str(), 0755) != 0 && errno != EEXIST) {
        std::fprintf(stderr, "%s: --out %s: %s\n", prog, o.out_dir.c_str(), std::strerror(errno));
        return 1;
    }

    tars::client::PairLog log;
    if (!log.open(o.out_dir + "/pairs.csv", &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    // Keeps only the newest good pair (rendering is slower than the camera);
    // bad datagrams are counted and dropped there (frame_rx.hpp).
    tars::client::FrameReceiver rx;
    rx.subscribe(lcm);
    long bad_size = 0;
    int fitted[2][2] = {{cam[0].width, cam[0].height}, {cam[1].width, cam[1].height}};

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    long rendered = 0, written = 0, errors = 0, no_joints = 0;
    std::vector<double> latency_ms;
    int64_t last_rx = tars_mono_us(), last_progress = 0;
    std::fprintf(stderr, "%s: waiting for TARS_STEREO on %s\n", prog,
                 o.lcm_url.empty() ? "LCM's default URL" : o.lcm_url.c_str());
    int rc = 0;
    const int64_t stop_at =
        o.duration_s > 0 ? tars_mono_us() + static_cast<int64_t>(o.duration_s * 1e6) : INT64_MAX;
    while (!g_stop && (o.count == 0 || written < o.count) && tars_mono_us() < stop_at) {
        // Drain everything queued, keeping the newest pair.
        int h = lcm.handleTimeout(100);
        while (h > 0)
            h = lcm.handleTimeout(0);
        if (h < 0 && !g_stop) { // a signal (EINTR) is not a receive failure
            std::fprintf(stderr, "%s: LCM receive failed\n", prog);
            rc = 1;
            break;
        }
        if (!rx.latest) {
            if ((tars_mono_us() - last_rx) / 1e6 > o.timeout_s) {
                std::fprintf(stderr,
                             "%s: no TARS_STEREO pair for %.1f s on %s; is tars-server "
                             "running there?\n",
                             prog, o.timeout_s,
                             o.lcm_url.empty() ? "LCM's default URL" : o.lcm_url.c_str());
                rc = 1;
                break;
            }
            continue;
        }
        last_rx = tars_mono_us();
        long skipped_bad = rx.bad_since_good;
        std::unique_ptr<tars::stereo_frame_t> f = std::move(rx.latest);
        if (rx.bad_frames() > rx.errors_logged && rx.errors_logged < 5) {
            rx.errors_logged++;
            std::fprintf(stderr, "%s: skipped a bad TARS_STEREO datagram: %s\n", prog,
                         rx.last_error.c_str());
        }
        cv::Mat img[2];
        if (!tars::client::decode_image(f->left, "left", &img[0], &err) ||
            !tars::client::decode_image(f->right, "right", &img[1], &err)) {
            if (errors++ < 5)
                std::fprintf(stderr, "%s: pair %lld: %s\n", prog,
                             static_cast<long long>(f->pair_id), err.c_str());
            continue;
        }
        // A resolution the calibration does not fit: skipped and counted;
        // the same aspect ratio: the calibration scaled, said once per size.
        if (fitted[0][0] != img[0].cols || fitted[0][1] != img[0].rows ||
            fitted[1][0] != img[1].cols || fitted[1][1] != img[1].rows) {
            tars::render::CameraModel scaled[2];
            std::string why[2];
            bool fit = !o.rectify;
            for (int e = 0; e < 2; e++)
                fit = tars::client::fit_calibration(cam[e], img[e].size(), &scaled[e], &why[e]) !=
                          tars::client::CalibFit::Mismatch &&
                      fit;
            std::unique_ptr<tars::client::StereoOverlay> re;
            if (fit)
                re = tars::client::StereoOverlay::create(robot, scaled[0], scaled[1], o.overlay,
                                                         &err);
            if (!re) {
                if (bad_size++ < 5)
                    std::fprintf(stderr, "%s: pair %lld: skipped: left %s; right %s%s\n", prog,
                                 static_cast<long long>(f->pair_id), why[0].c_str(), why[1].c_str(),
                                 o.rectify ? " (no scaling with --rectify)" : "");
                continue;
            }
            std::fprintf(stderr, "%s: left %s; right %s\n", prog, why[0].c_str(), why[1].c_str());
            overlay = std::move(re);
            for (int e = 0; e < 2; e++) {
                fitted[e][0] = img[e].cols;
                fitted[e][1] = img[e].rows;
            }
        }
        cv::Mat raw[2];
        if (o.save_raw) {
            raw[0] = img[0].clone();
            raw[1] = img[1].clone();
        }
        const tars::joint_state_t *js = f->joints.num_joints == 6 ? &f->joints
                                        : rx.have_joints && rx.last_joints.num_joints == 6
                                            ? &rx.last_joints
                                            : nullptr;
        if (o.rectify) {
            bool ok = true;
            for (int e = 0; e < 2 && ok; e++) {
                cv::Mat r;
                ok = tars::client::rectify_frame(rect[e], img[e], &r, &err);
                img[e] = r;
            }
            if (!ok) {
                if (errors++ < 5)
                    std::fprintf(stderr, "%s: pair %lld: %s\n", prog,
                                 static_cast<long long>(f->pair_id), err.c_str());
                continue;
            }
        }
        reg = {};
        if (js) {
            tars::kin::JointVector q;
            for (int i = 0; i < 6; i++)
                q[i] = js->q[i];
            reg = reg_monitor.measure(img[0], img[1], q); // before the overlay is drawn
            if (!overlay->compose(q, js->gripper, img[0], img[1], &err)) {
                std::fprintf(stderr, "%s: pair %lld: %s\n", prog,
                             static_cast<long long>(f->pair_id), err.c_str());
                rc = 1;
                break;
            }
        } else {
            no_joints++;
        }
        tars::client::registration_columns(reg, reg_px);
        rendered++;
        // Same host only: capture_us is the server's CLOCK_MONOTONIC.
        int64_t composited_us = tars_mono_us();
        latency_ms.push_back((composited_us - f->left.capture_us) / 1000.0);
        if ((rendered - 1) % o.every) {
            // Logged all the same: latency statistics want every pair.
            if (!log.append(*f, js, composited_us, false, &err, reg_px)) {
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
                rc = 1;
                break;
            }
            continue;
        }
        if (o.hud) {
            // The older image's capture time: the age of the oldest data shown.
            int64_t capture_us = std::min(f->left.capture_us, f->right.capture_us);
            tars::render::HudState hud =
                hud_state(robot, o.overlay, js, f->pair_id, (composited_us - capture_us) / 1000.0);
            hud.skipped_bad = skipped_bad;
            hud.bad_total = rx.bad_frames() + bad_size + errors;
            hud.joints_stale = js == &rx.last_joints;
            tars::client::registration_to_hud(reg, &hud);
            bool drawn = true;
            for (int e = 0; e < 2 && drawn; e++)
                drawn = tars::render::draw_hud(img[e], hud, nullptr, &err);
            if (!drawn) {
                std::fprintf(stderr, "%s: pair %lld: %s\n", prog,
                             static_cast<long long>(f->pair_id), err.c_str());
                rc = 1;
                break;
            }
        }
        char name[96];
        bool ok = true;
        if (o.layout != tars::render::Layout::Separate) {
            cv::Mat packed;
            ok = tars::render::combine_stereo(img[0], img[1], o.layout, &packed, &err);
            std::snprintf(name, sizeof name, "/pair_%06lld_%s.png",
                          static_cast<long long>(f->pair_id), tars::render::layout_name(o.layout));
            if (ok)
                ok = write_png(o.out_dir + name, packed, &err);
        }
        for (int e = 0; e < 2 && ok; e++) {
            std::snprintf(name, sizeof name, "/pair_%06lld_%s.png",
                          static_cast<long long>(f->pair_id), e ? "right" : "left");
            if (o.layout == tars::render::Layout::Separate)
                ok = write_png(o.out_dir + name, img[e], &err);
            if (ok && o.save_raw) {
                std::snprintf(name, sizeof name, "/pair_%06lld_%s_raw.png",
                              static_cast<long long>(f->pair_id), e ? "right" : "left");
                ok = write_png(o.out_dir + name, raw[e], &err);
            }
        }
        if (ok)
            ok = log.append(*f, js, composited_us, true, &err, reg_px);
        if (!ok) {
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            rc = 1;
            break;
        }
        written++;
        if (tars_mono_us() - last_progress > 1000000 || written == o.count) {
            last_progress = tars_mono_us();
            std::fprintf(stderr, "%s: wrote %ld%s%s pairs (latest pair %lld)\n", prog, written,
                         o.count ? "/" : "", o.count ? std::to_string(o.count).c_str() : "",
                         static_cast<long long>(f->pair_id));
        }
    }
    std::sort(latency_ms.begin(), latency_ms.end());
    double med = latency_ms.empty() ? 0 : latency_ms[latency_ms.size() / 2];
    std::fprintf(stderr,
                 "%s: received %ld pairs, rendered %ld, wrote %ld to %s; skipped %ld "
                 "(newer pair arrived), %ld without joint state, %ld undecodable, %ld with "
                 "non-finite joints, %ld of a size the calibration does not fit; %ld bad "
                 "TARS_JOINT_STATE; capture->composited median %.1f ms\n",
                 prog, rx.received, rendered, written, o.out_dir.c_str(), rx.superseded, no_joints,
                 errors + rx.undecodable, rx.bad_joints, bad_size, rx.bad_joint_state, med);
    return rc;
}
