// tars-render: draws the PUMA (and optional scene objects) at given joint
// angles as seen by a calibrated camera, into a PNG (and a label mask).
#include "kin/arm_geometry.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/renderer.hpp"
#include "render/scene_file.hpp"
#include "joint_list.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

const char *kProg = "tars-render";

void usage(FILE *f)
{
    std::fprintf(f,
                 "usage: %s --camera CAM.yaml --pose POSE.yaml --joints q1,...,q6 --out OUT.png\n"
                 "       [--scene SCENE.yaml] [--background IMG] [--segments N]\n"
                 "       [--mode solid|wire] [--mask MASK.png] [--gripper OPEN]\n"
                 "       [--gl osmesa|egl|auto]\n"
                 "Renders the PUMA 560 at joint angles q (radians) over a calibrated camera.\n"
                 "  --camera      ROS camera_info YAML (plumb_bob); sets the output size\n"
                 "  --pose        YAML with T_camera_base (4x4 row-major, base -> camera, m)\n"
                 "  --joints      six comma-separated joint angles in radians (deg by\n"
                 "                suffix: 0,45deg,...)\n"
                 "  --scene       YAML 'objects:' list (spheres, boxes, cylinders; base frame)\n"
                 "  --background  image drawn under the overlay (must match the camera size);\n"
                 "                without it the background is black\n"
                 "  --segments    most facets a cylinder or sphere gets, 3..1024 (default 50;\n"
                 "                fewer where 0.25 px of silhouette needs fewer)\n"
                 "  --mode        solid (default) or wire\n"
                 "  --gl          GL backend: osmesa (default), egl (surfaceless, no display)\n"
                 "                or auto (EGL if it can be created, else OSMesa)\n"
                 "  --gripper     gripper opening 0 (closed) .. 1 (open), default 0.5\n"
                 "  --out         output PNG (BGR)\n"
                 "  --mask        8-bit PNG: 0 background, 1-6 links, 7 gripper, object ids\n",
                 kProg);
}

// Exit codes (docs/conventions.md): 2 for the command line or a file it
// names, 1 for a failure while rendering or writing.
[[noreturn]] void die(const std::string &msg, int code = 1)
{
    std::fprintf(stderr, "%s: %s\n", kProg, msg.c_str());
    std::exit(code);
}

[[noreturn]] void usage_error(const std::string &msg)
{
    die(msg, 2);
}

bool parse_double(const std::string &s, double *out)
{
    if (s.empty())
        return false;
    char *end = nullptr;
    errno = 0;
    double v = std::strtod(s.c_str(), &end);
    if (errno != 0 || *end != '\0' || !std::isfinite(v))
        return false;
    *out = v;
    return true;
}

// Writes via a temporary file in the same directory and renames it, so a
// failure never leaves a half-written image behind.
bool write_png_atomic(const std::string &path, const cv::Mat &img, std::string *err)
{
    std::string tmp = path + ".tmp." + std::to_string(getpid()) + ".png";
    bool ok = false;
    try {
        ok = cv::imwrite(tmp, img);
    } catch (const cv::Exception &e) {
        *err = path + ": " + e.what();
        std::remove(tmp.c_str());
        return false;
    }
    if (!ok) {
        *err = path + ": cannot write PNG";
        std::remove(tmp.c_str());
        return false;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": rename: " + std::strerror(errno);
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

} // namespace

int main(int argc, char **argv)
{
    std::string cam_path, pose_path, joints, scene_path, bg_path, out_path, mask_path;
    std::string mode = "solid";
    std::string gl_backend = "osmesa";
    int segments = 50;
    double gripper = 0.5;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        }
        static const char *const known[] = {"--camera",     "--pose",     "--joints", "--scene",
                                            "--background", "--out",      "--mask",   "--mode",
                                            "--gl",         "--segments", "--gripper"};
        if (std::find(std::begin(known), std::end(known), a) == std::end(known))
            usage_error("unknown option " + a + " (see --help)");
        if (i + 1 >= argc)
            usage_error("option " + a + " needs a value (see --help)");
        std::string v = argv[++i];
        if (a == "--camera")
            cam_path = v;
        else if (a == "--pose")
            pose_path = v;
        else if (a == "--joints")
            joints = v;
        else if (a == "--scene")
            scene_path = v;
        else if (a == "--background")
            bg_path = v;
        else if (a == "--out")
            out_path = v;
        else if (a == "--mask")
            mask_path = v;
        else if (a == "--mode")
            mode = v;
        else if (a == "--gl")
            gl_backend = v;
        else if (a == "--segments") {
            double s;
            if (!parse_double(v, &s) || s != std::floor(s) || s < 3 || s > 1024)
                usage_error("--segments: '" + v + "' is not an integer in 3..1024");
            segments = static_cast<int>(s);
        } else if (a == "--gripper") {
            if (!parse_double(v, &gripper) || gripper < 0 || gripper > 1)
                usage_error("--gripper: '" + v + "' is not a number in 0..1");
        }
    }
    if (cam_path.empty() || pose_path.empty() || joints.empty() || out_path.empty())
        usage_error("--camera, --pose, --joints and --out are required (see --help)");
    if (gl_backend != "osmesa" && gl_backend != "egl" && gl_backend != "auto")
        usage_error("--gl: '" + gl_backend + "' is not osmesa, egl or auto");
    if (mode != "solid" && mode != "wire")
        usage_error("--mode: '" + mode + "' is not solid or wire");

    tars::kin::JointVector q;
    {
        char why[256];
        if (tars_joint_list_parse(joints.c_str(), q.data(), 6, why, sizeof why) < 0)
            usage_error(std::string("--joints ") + why);
    }

    std::string err;
    tars::render::CameraModel cam;
    if (!tars::render::load_camera(cam_path, pose_path, &cam, &err))
        usage_error(err);
    tars::SceneGeometry scene;
    if (!scene_path.empty() && !tars::render::load_scene_file(scene_path, &scene, &err))
        usage_error(err);

    cv::Mat frame;
    if (!bg_path.empty()) {
        try {
            frame = cv::imread(bg_path, cv::IMREAD_COLOR);
        } catch (const cv::Exception &e) {
            usage_error(bg_path + ": " + e.what());
        }
        if (frame.empty())
            usage_error(bg_path + ": cannot read image");
        if (frame.cols != cam.width || frame.rows != cam.height)
            usage_error(bg_path + ": background is " + std::to_string(frame.cols) + "x" +
                        std::to_string(frame.rows) + " but " + cam_path +
                        " image_width/image_height is " + std::to_string(cam.width) + "x" +
                        std::to_string(cam.height));
    } else {
        frame = cv::Mat::zeros(cam.height, cam.width, CV_8UC3);
    }

    const tars::kin::RobotModel model = tars::kin::RobotModel::puma560();
    const tars::SceneGeometry arm = tars::kin::arm_geometry(model, q, gripper);

    auto ctx = tars::render::make_gl_context(gl_backend, cam.width, cam.height, &err);
    if (!ctx)
        die(err);
    tars::render::Renderer renderer(std::move(ctx));
    tars::render::DrawStyle arm_style = tars::render::DrawStyle::actual();
    tars::render::DrawStyle scene_style = tars::render::DrawStyle::scene();
    for (auto *s : {&arm_style, &scene_style}) {
        s->segments = segments;
        s->mode = mode == "wire" ? tars::render::DrawMode::Wire : tars::render::DrawMode::Solid;
    }
    tars::render::Overlay ov;
    if (!renderer.draw(cam, {{&arm, arm_style}, {&scene, scene_style}}, &ov, &err))
        die(cam_path + ": render: " + err);
    if (!tars::render::composite(frame, ov, &err))
        die(err);
    if (!write_png_atomic(out_path, frame, &err))
        die(err);
    if (!mask_path.empty() && !write_png_atomic(mask_path, ov.mask, &err))
        die(err);
    return 0;
}
