// tars-point: the 3D point (robot base frame, m) under a pixel of the left
// image, from the next stereo pair on the bus (docs/stereo.md).
//
//   tars-point --lcm URL --calib DIR --pixel U,V     ->  "x y z" and exit 0
#include <lcm/lcm-cpp.hpp>

#include <getopt.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "depth/pointer.hpp"
#include "depth/rectification.hpp"
#include "depth/stereo_depth.hpp"
#include "frame_decode.hpp"
#include "frame_rx.hpp"
#include "lcm_url.hpp"
#include "render/camera_model.hpp"
#include "tars_time.h"

namespace
{

const char *prog = "tars-point";

void usage(FILE *f)
{
    std::fprintf(f,
                 "usage: %s --lcm URL --calib DIR --pixel U,V [--right] [--timeout S]\n"
                 "          [--scale S] [--matcher bm|sgbm] [--verbose]\n"
                 "Takes the next stereo pair from TARS_STEREO, computes its depth and prints the\n"
                 "3D point under pixel U,V of the left image as one line \"x y z\" (metres, robot\n"
                 "base frame), refined by matching along the epipolar line at full resolution.\n"
                 "  --lcm URL      LCM URL of the site (with recv_buf_size for video)\n"
                 "  --calib DIR    left.yaml, left_pose.yaml, right.yaml, right_pose.yaml, as for\n"
                 "                 tars-client (the rectification is computed from the two poses)\n"
                 "  --pixel U,V    the pixel, in the raw left image (x right, y down)\n"
                 "  --right        U,V is a pixel of the right image instead\n"
                 "  --timeout S    wait at most S seconds for a pair (default 5)\n"
                 "  --scale S      disparity resolution / image resolution (default 0.5)\n"
                 "  --matcher M    bm (default) or sgbm\n"
                 "  --verbose      also print, on stderr, the match in the other image, the\n"
                 "                 disparity and the correlation\n"
                 "  -h, --help     this text\n"
                 "Exit: 0 printed; 1 no pair in time, LCM failure, an image the calibration does\n"
                 "not fit, or no valid depth at the pixel (the reason on stderr); 2 usage or\n"
                 "calibration error.\n",
                 prog);
}

} // namespace

int main(int argc, char **argv)
{
    std::string url, calib, pixel;
    double timeout_s = 5, scale = 0.5;
    bool right = false, verbose = false;
    tars::depth::DepthOptions dopt;
    static const option opts[] = {
        {"lcm", required_argument, nullptr, 'l'},     {"calib", required_argument, nullptr, 'c'},
        {"pixel", required_argument, nullptr, 'p'},   {"right", no_argument, nullptr, 'r'},
        {"timeout", required_argument, nullptr, 't'}, {"scale", required_argument, nullptr, 's'},
        {"matcher", required_argument, nullptr, 'm'}, {"verbose", no_argument, nullptr, 'v'},
        {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0}};
    argv[0] = const_cast<char *>(prog);
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        char *end = nullptr;
        switch (c) {
        case 'l':
            url = optarg;
            break;
        case 'c':
            calib = optarg;
            break;
        case 'p':
            pixel = optarg;
            break;
        case 'r':
            right = true;
            break;
        case 'v':
            verbose = true;
            break;
        case 't':
            timeout_s = std::strtod(optarg, &end);
            if (end == optarg || *end || !(timeout_s > 0) || timeout_s > 3600) {
                std::fprintf(stderr, "%s: --timeout: '%s' is not a time in seconds\n", prog,
                             optarg);
                return 2;
            }
            break;
        case 's':
            scale = std::strtod(optarg, &end);
            if (end == optarg || *end || !(scale > 0 && scale <= 1)) {
                std::fprintf(stderr, "%s: --scale: '%s' is not a number in (0, 1]\n", prog, optarg);
                return 2;
            }
            break;
        case 'm':
            if (!tars::depth::parse_matcher(optarg, &dopt.matcher)) {
                std::fprintf(stderr, "%s: --matcher: '%s' is not bm or sgbm\n", prog, optarg);
                return 2;
            }
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (calib.empty() || pixel.empty()) {
        std::fprintf(stderr, "%s: %s is required (see --help)\n", prog,
                     calib.empty() ? "--calib DIR" : "--pixel U,V");
        return 2;
    }
    cv::Point2d px;
    if (!tars::depth::parse_pixel(pixel, &px)) {
        std::fprintf(stderr, "%s: --pixel: '%s' is not U,V (two numbers)\n", prog, pixel.c_str());
        return 2;
    }
    std::string err, warn;
    if (!url.empty() && !tars::client::check_lcm_url(url, 2L * 640 * 480 * 3, &warn, &err)) {
        std::fprintf(stderr, "%s: --lcm %s: %s\n", prog, url.c_str(), err.c_str());
        return 2;
    }
    if (!warn.empty())
        std::fprintf(stderr, "%s: warning: %s\n", prog, warn.c_str());
    tars::render::CameraModel cam[2];
    if (!tars::render::load_camera(calib + "/left.yaml", calib + "/left_pose.yaml", &cam[0],
                                   &err) ||
        !tars::render::load_camera(calib + "/right.yaml", calib + "/right_pose.yaml", &cam[1],
                                   &err)) {
        std::fprintf(stderr, "%s: --calib %s: %s\n", prog, calib.c_str(), err.c_str());
        return 2;
    }
    dopt.scale = scale;
    tars::depth::StereoRectification rect;
    if (!tars::depth::rectify_from_poses(cam[0], cam[1], scale, &rect, &err)) {
        std::fprintf(stderr, "%s: --calib %s: %s\n", prog, calib.c_str(), err.c_str());
        return 2;
    }

    lcm::LCM lcm(url);
    if (!lcm.good()) {
        std::fprintf(stderr, "%s: cannot open LCM %s\n", prog,
                     url.empty() ? "(default)" : url.c_str());
        return 1;
    }
    tars::client::FrameReceiver rx;
    rx.subscribe(lcm);
    const int64_t deadline = tars_mono_us() + static_cast<int64_t>(timeout_s * 1e6);
    while (!rx.latest && tars_mono_us() < deadline) {
        const int left_ms = static_cast<int>((deadline - tars_mono_us()) / 1000);
        if (lcm.handleTimeout(std::max(1, std::min(left_ms, 100))) < 0) {
            std::fprintf(stderr, "%s: LCM receive failed\n", prog);
            return 1;
        }
    }
    if (!rx.latest) {
        std::fprintf(stderr, "%s: no stereo pair on TARS_STEREO within %.1f s%s%s\n", prog,
                     timeout_s, rx.last_error.empty() ? "" : " (last bad one: ",
                     rx.last_error.empty() ? "" : (rx.last_error + ")").c_str());
        return 1;
    }
    cv::Mat img[2];
    if (!tars::client::decode_image(rx.latest->left, "left", &img[0], &err) ||
        !tars::client::decode_image(rx.latest->right, "right", &img[1], &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    if (img[0].size() != rect.full || img[1].size() != rect.full) {
        // Another resolution of the same aspect ratio scales the calibration.
        tars::render::CameraModel scaled[2];
        for (int e = 0; e < 2; e++)
            if (tars::client::fit_calibration(cam[e], img[e].size(), &scaled[e], &err) ==
                tars::client::CalibFit::Mismatch) {
                std::fprintf(stderr, "%s: %s image: %s\n", prog, e ? "right" : "left", err.c_str());
                return 1;
            }
        if (!tars::depth::rectify_from_poses(scaled[0], scaled[1], scale, &rect, &err)) {
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            return 1;
        }
    }
    tars::depth::StereoDepth sd(rect, dopt);
    tars::depth::DepthFrame f;
    if (!sd.compute(img[0], img[1], &f, &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    tars::depth::PointResult p;
    if (!tars::depth::point_at(rect, f, img[0], img[1], right ? 1 : 0, px, &p, &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    std::printf("%.4f %.4f %.4f\n", p.p_base.x(), p.p_base.y(), p.p_base.z());
    if (verbose)
        std::fprintf(stderr,
                     "%s: left (%.2f, %.2f) right (%.2f, %.2f), disparity %.3f px (depth map "
                     "%.2f), correlation %.3f, range %.3f m\n",
                     prog, p.px[0].x, p.px[0].y, p.px[1].x, p.px[1].y, p.disparity,
                     p.coarse_disparity, p.score, p.p_camera.norm());
    return 0;
}
