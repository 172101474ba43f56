#include "joint_list.h"
#include "client_options.hpp"

#include "depth/pointer.hpp"

#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace tars::client
{
namespace
{

const char *prog = "tars-client";

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: %s [--headless] [--lcm URL] (--calib DIR | --left-camera CAM.yaml\n"
        "       --left-pose POSE.yaml --right-camera CAM.yaml --right-pose POSE.yaml)\n"
        "       [--robot FILE] [--out DIR] [--count N] [--every K] [--timeout S] [--duration S]\n"
        "       [--segments N] [--mode solid|wire] [--gl osmesa|egl|auto] [--save-raw] [--scene "
        "SCENE.yaml]\n"
        "       [--phantom q1,...,q6] [--plan PLAN.yaml] [--rectify] [--layout L]\n"
        "       [--hud | --no-hud] [--script FILE] [--key FILE] [--sender NAME]\n"
        "       [--fullscreen] [--display N] [--log FILE [--seek S]] [--no-stamps]\n"
        "       [--occlusion on|off] [--point U,V]... [--depth-scale S] [--depth-matcher M]\n"
        "       [--obstacles on|off] [--registration newest|every|off]\n"
        "\n"
        "Receives stereo pairs on TARS_STEREO and draws the arm at the joint state sampled\n"
        "at each pair's capture time into both images. Without --headless: the operator's\n"
        "window (SDL2 + Dear ImGui; keys and panels in docs/operator.md): move the phantom,\n"
        "author, preview, validate and send a plan, STOP (Esc). With --headless: writes the\n"
        "pairs as DIR/pair_NNNNNN_left.png and _right.png.\n"
        "  --calib DIR     DIR/left.yaml, DIR/right.yaml (ROS camera_info) and\n"
        "                  DIR/left_pose.yaml, DIR/right_pose.yaml (T_camera_base)\n"
        "  --out DIR       where the pairs go, created with its parents (default\n"
        "                  ./tars-client-out)\n"
        "  --count N       exit 0 after writing N pairs (default: run until SIGINT)\n"
        "  --every K       write every K-th rendered pair (default 1)\n"
        "  --timeout S     exit 1 if no pair arrives for S seconds (default 10)\n"
        "  --duration S    exit 0 after S seconds (with --count: whichever comes first)\n"
        "  --gl BACKEND    osmesa (default), egl (surfaceless: Mesa, or a GPU) or auto\n"
        "  --segments N    most facets a cylinder gets, 3..256 (default 50; fewer where\n"
        "                  0.25 px of silhouette needs fewer)\n"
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
        "  --script FILE   timed input events (key, master-arm, open) fed to the operator\n"
        "                  state machine, headless or in the window (docs/operator.md)\n"
        "  --key FILE      the shared key (tars-keygen) that signs plans and commands;\n"
        "                  without it Send is disabled\n"
        "  --sender NAME   the name signed plans carry (default tars-client@HOST)\n"
        "  --fullscreen    the window fullscreen on --display N (default 0), for an HMD\n"
        "  --log FILE      with --headless: render every pair of an lcm-logger file\n"
        "                  (TARS_STEREO and TARS_JOINT_STATE) instead of listening; exit 1\n"
        "                  if the log is damaged (reported with its byte offset)\n"
        "  --seek S        with --log: start S seconds into the log\n"
        "  --no-stamps     do not publish stage timestamps on TARS_LATENCY (tars-latency)\n"
        "  --occlusion on|off  real objects hide the phantom: stereo depth on its own\n"
        "                  thread, the phantom drawn faintly where the video is nearer\n"
        "                  (default off; the window's Depth panel switches it)\n"
        "  --point U,V     the 3D point under left pixel U,V from stereo, printed once\n"
        "                  (m, base frame) and marked in both eyes; twice: a tape measure\n"
        "  --depth-scale S disparity resolution / image resolution (default 0.5)\n"
        "  --depth-matcher M  bm (default) or sgbm (docs/stereo.md)\n"
        "  --obstacles on|off  unknown obstacles in the plan check: a voxel map of the\n"
        "                  stereo depth (the arm removed); a plan segment whose arm passes\n"
        "                  through it is flagged and Send stays disabled (default off)\n"
        "  --registration R  the live registration error from the flange marker\n"
        "                  (docs/calibration.md): newest (default: measured on its own\n"
        "                  thread at most every 200 ms; the HUD and pairs.csv show the\n"
        "                  newest), every (in line on every pair, exact per pair but it\n"
        "                  delays each pair by the marker search), off\n"
        "With --plan FILE the window loads FILE at start and Ctrl+S writes it.\n"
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

} // namespace

// "q1,...,q6" in radians (deg by suffix), exactly six finite numbers.
bool parse_joints(const char *s, tars::kin::JointVector *q, std::string *why)
{
    char err[256];
    if (tars_joint_list_parse(s, q->data(), 6, err, sizeof err) < 0) {
        *why = err;
        return false;
    }
    return true;
}

int parse_client_args(int argc, char **argv, Options *o)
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
        SCRIPT,
        KEY,
        SENDER,
        DISPLAY,
        FULLSCREEN,
        LOG,
        SEEK,
        NO_STAMPS,
        OCCLUSION,
        OBSTACLES,
        POINT,
        DEPTH_SCALE,
        DEPTH_MATCHER,
        REGISTRATION,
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
                                  {"script", required_argument, nullptr, SCRIPT},
                                  {"key", required_argument, nullptr, KEY},
                                  {"sender", required_argument, nullptr, SENDER},
                                  {"display", required_argument, nullptr, DISPLAY},
                                  {"fullscreen", no_argument, nullptr, FULLSCREEN},
                                  {"log", required_argument, nullptr, LOG},
                                  {"seek", required_argument, nullptr, SEEK},
                                  {"no-stamps", no_argument, nullptr, NO_STAMPS},
                                  {"occlusion", required_argument, nullptr, OCCLUSION},
                                  {"obstacles", required_argument, nullptr, OBSTACLES},
                                  {"point", required_argument, nullptr, POINT},
                                  {"depth-scale", required_argument, nullptr, DEPTH_SCALE},
                                  {"depth-matcher", required_argument, nullptr, DEPTH_MATCHER},
                                  {"registration", required_argument, nullptr, REGISTRATION},
                                  {"help", no_argument, nullptr, HELP},
                                  {nullptr, 0, nullptr, 0}};
    int c;
    long v;
    argv[0] = const_cast<char *>(prog); // getopt's messages name the tool, not its path
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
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
            o->phantom_given = true;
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
        case OCCLUSION:
            if (std::strcmp(optarg, "on") && std::strcmp(optarg, "off")) {
                std::fprintf(stderr, "%s: --occlusion: '%s' is not on or off\n", prog, optarg);
                return 2;
            }
            o->depth.occlusion = std::strcmp(optarg, "on") == 0;
            break;
        case OBSTACLES:
            if (std::strcmp(optarg, "on") && std::strcmp(optarg, "off")) {
                std::fprintf(stderr, "%s: --obstacles: '%s' is not on or off\n", prog, optarg);
                return 2;
            }
            o->depth.obstacles = std::strcmp(optarg, "on") == 0;
            break;
        case POINT: {
            cv::Point2d px;
            if (!tars::depth::parse_pixel(optarg, &px)) {
                std::fprintf(stderr, "%s: --point: '%s' is not U,V (two numbers)\n", prog, optarg);
                return 2;
            }
            if (o->depth.points.size() >= 2) {
                std::fprintf(stderr, "%s: --point: at most two (a tape measure)\n", prog);
                return 2;
            }
            o->depth.points.push_back(px);
            break;
        }
        case DEPTH_SCALE: {
            char *end;
            double sc = std::strtod(optarg, &end);
            if (end == optarg || *end || !(sc > 0 && sc <= 1)) {
                std::fprintf(stderr, "%s: --depth-scale: '%s' is not a number in (0, 1]\n", prog,
                             optarg);
                return 2;
            }
            o->depth.options.scale = sc;
            break;
        }
        case DEPTH_MATCHER:
            if (!tars::depth::parse_matcher(optarg, &o->depth.options.matcher)) {
                std::fprintf(stderr, "%s: --depth-matcher: '%s' is not bm or sgbm\n", prog, optarg);
                return 2;
            }
            break;
        case REGISTRATION: {
            using R = Options::Registration;
            const std::string r = optarg;
            if (r == "newest")
                o->registration = R::Newest;
            else if (r == "every")
                o->registration = R::Every;
            else if (r == "off")
                o->registration = R::Off;
            else {
                std::fprintf(stderr, "%s: --registration: '%s' is not newest, every or off\n", prog,
                             optarg);
                return 2;
            }
            break;
        }
        case NO_HUD:
            o->hud = false;
            break;
        case SCRIPT:
            o->script_file = optarg;
            break;
        case KEY:
            o->key_file = optarg;
            break;
        case SENDER:
            o->sender = optarg;
            break;
        case DISPLAY:
            if (!parse_long(optarg, 0, 63, &v)) {
                std::fprintf(stderr, "%s: --display: '%s' is not a display index 0..63\n", prog,
                             optarg);
                return 2;
            }
            o->display = static_cast<int>(v);
            break;
        case FULLSCREEN:
            o->fullscreen = true;
            break;
        case LOG:
            o->log_file = optarg;
            break;
        case SEEK: {
            char *end;
            o->seek_s = std::strtod(optarg, &end);
            if (end == optarg || *end || !(o->seek_s >= 0) || o->seek_s > 1e9) {
                std::fprintf(stderr, "%s: --seek: '%s' is not a time in seconds\n", prog, optarg);
                return 2;
            }
            break;
        }
        case NO_STAMPS:
            o->stamps = false;
            break;
        case 'h':
        case HELP:
            usage(stdout);
            return -1;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (!o->log_file.empty() && !o->headless) {
        std::fprintf(stderr, "%s: --log %s: replaying a log needs --headless\n", prog,
                     o->log_file.c_str());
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

} // namespace tars::client
