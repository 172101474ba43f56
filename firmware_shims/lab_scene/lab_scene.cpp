// The filmed lab (lab_scene.h): per frame, the arm at its ground-truth state
// at the frame's timestamp, drawn by tars::render::Renderer over the static
// background (lab_background.cpp), then vignetting and sensor noise.
//
// Cost per 640x480 frame: a memcpy of the background, one Renderer::draw of
// the arm (+ objects) which only touches the tiles they cover, a composite
// over that region and one pass of noise from a precomputed table.
#include "lab_scene.h"
#include "tars_time.h"

#include "lab_background.hpp"
#include "truth_ring.h"

#include "depth/raycast.hpp"
#include "calib/flange_marker.hpp"
#include "calib/target_render.hpp"
#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/gl_context.hpp"
#include "render/renderer.hpp"
#include "render/scene_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace
{

// How long render() waits for the controller's next sample when the frame
// is newer than the ring. Short: every microsecond here is delivery latency
// of the frame. Past it the state is extrapolated from the last 10 ms of the
// ring (the servo is acceleration-limited, so over a few tens of ms that is
// exact to well under a milliradian) up to kExtrapolateUs, then held.
constexpr int64_t kWaitForTruthUs = 3000;
constexpr int64_t kExtrapolateUs = 60000;
constexpr int64_t kSlopeBaseUs = 10000;
// The ring is looked for (again) at most this often while missing or stale.
constexpr int64_t kReopenEveryUs = 250000;
// A ring whose newest sample is this much older than the frame has lost its
// writer (the emulator was restarted and made a new ring under the name).
constexpr int64_t kStaleUs = 1000000;
constexpr size_t kNoiseSlack = 8192; // per-frame offsets into the noise table
// The marker plate's mask id: above the scene files' usual ids, below 255.
constexpr uint8_t kMaskMarker = 253;
// The printed marker's black and white, in grey levels before vignetting.
constexpr double kInkBlack = 28, kInkWhite = 226;

uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

// The renderer's camera at another output size: the same lens, sampled by
// a scaled pixel grid (pixel centres stay centres).
tars::render::CameraModel scaled(tars::render::CameraModel cam, int w, int h)
{
    if (cam.width == w && cam.height == h)
        return cam;
    double sx = static_cast<double>(w) / cam.width, sy = static_cast<double>(h) / cam.height;
    cam.K(0, 0) *= sx;
    cam.K(0, 1) *= sx;
    cam.K(0, 2) = (cam.K(0, 2) + 0.5) * sx - 0.5;
    cam.K(1, 1) *= sy;
    cam.K(1, 2) = (cam.K(1, 2) + 0.5) * sy - 0.5;
    cam.width = w;
    cam.height = h;
    return cam;
}

} // namespace

struct tars_lab_scene {
    tars::render::CameraModel cam;
    tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    std::unique_ptr<tars::render::Renderer> renderer;
    tars::lab::Background bg;
    tars::SceneGeometry objects;
    std::string truth_name;
    tars_truth_ring *truth = nullptr;
    int64_t last_open_try_us = -kReopenEveryUs;
    std::vector<int8_t> noise; // Gaussian, w*h*3 + kNoiseSlack entries
    uint64_t seed = 0;
    tars::render::Overlay ov;
    std::vector<tars::render::DrawItem> items;
    tars::SceneGeometry arm;
    tars::depth::PixelRays rays; // pixel centres, full size: the arm's exact depth
    tars::depth::ModelDepth arm_depth;
    // The flange marker (cfg->marker): its definition, its printed face and
    // the lens's rays, 3x3 per pixel, computed once.
    bool marker = false;
    tars::calib::FlangeMarker fm;
    std::unique_ptr<tars::calib::TargetFace> face;
    tars::calib::RayMap marker_rays;
    std::vector<tars::calib::TargetSample> samples;
    // The last frame drawn with the arm, before its noise, and the state it
    // was drawn at: an arm at rest (a registration stop, a rehearsal) is
    // filmed again from it instead of rendered again. last_rc -1: none.
    std::vector<uint8_t> last_clean;
    double last_q[6] = {0, 0, 0, 0, 0, 0}, last_gripper = 0;
    int last_rc = -1;

    ~tars_lab_scene()
    {
        tars_truth_ring_destroy(truth);
    }
};

namespace
{

void try_open_truth(tars_lab_scene *s, int64_t now)
{
    if (now - s->last_open_try_us < kReopenEveryUs)
        return;
    s->last_open_try_us = now;
    char err[300];
    tars_truth_ring *r = tars_truth_ring_open(s->truth_name.c_str(), err, sizeof err);
    if (r) {
        tars_truth_ring_destroy(s->truth);
        s->truth = r;
    }
}

// The state to draw at t_us: 0 interpolated, 1 nearest available, 2 none.
int truth_at(tars_lab_scene *s, int64_t t_us, tars_truth_sample *out)
{
    if (!s->truth)
        try_open_truth(s, tars_mono_us());
    if (!s->truth)
        return 2;
    int rc = tars_truth_ring_at(s->truth, t_us, out);
    // The producer draws a frame just after its exposure time; the
    // controller's sample for that instant may be a tick away.
    int64_t deadline = tars_mono_us() + kWaitForTruthUs;
    while (rc == -EAGAIN && t_us - out->t_us < kWaitForTruthUs && tars_mono_us() < deadline) {
        timespec ts{0, 500000};
        nanosleep(&ts, nullptr);
        rc = tars_truth_ring_at(s->truth, t_us, out);
    }
    if (rc == -ENODATA || rc == -ESTALE)
        return rc == -ENODATA ? 2 : (tars_truth_ring_latest(s->truth, out) == 0 ? 1 : 2);
    if (rc == -EAGAIN && t_us - out->t_us > kStaleUs)
        try_open_truth(s, tars_mono_us()); // the writer may have made a new ring
    if (rc == -EAGAIN && t_us - out->t_us <= kExtrapolateUs) {
        tars_truth_sample prev;
        const tars_truth_sample newest = *out;
        if (tars_truth_ring_at(s->truth, newest.t_us - kSlopeBaseUs, &prev) == 0 &&
            newest.t_us > prev.t_us) {
            double k = static_cast<double>(t_us - newest.t_us) / (newest.t_us - prev.t_us);
            for (int j = 0; j < 6; j++)
                out->q[j] = newest.q[j] + k * (newest.q[j] - prev.q[j]);
            out->gripper =
                std::clamp(newest.gripper + k * (newest.gripper - prev.gripper), 0.0, 1.0);
            out->t_us = t_us;
            return 0;
        }
    }
    return rc == 0 ? 0 : 1;
}

void make_noise(tars_lab_scene *s, size_t n, double sigma)
{
    s->noise.resize(n + kNoiseSlack);
    uint64_t x = s->seed ^ 0x6C62272E07BB0142ull;
    for (size_t i = 0; i < s->noise.size(); i += 2) {
        // Box-Muller: two independent normals per pair of uniforms.
        double u1 = (static_cast<double>(splitmix64(&x) >> 11) + 1.0) * (1.0 / 9007199254740993.0);
        double u2 = static_cast<double>(splitmix64(&x) >> 11) * (1.0 / 9007199254740992.0);
        double r = sigma * std::sqrt(-2.0 * std::log(u1));
        double a = std::clamp(std::lround(r * std::cos(2 * M_PI * u2)), -127L, 127L);
        double b = std::clamp(std::lround(r * std::sin(2 * M_PI * u2)), -127L, 127L);
        s->noise[i] = static_cast<int8_t>(a);
        if (i + 1 < s->noise.size())
            s->noise[i + 1] = static_cast<int8_t>(b);
    }
}

// Over the background already in rgb: the overlay's premultiplied colour,
// darkened by the lens's vignetting like everything else the lens sees.
// Where the room has an object at a pixel, the arm is drawn there only if
// its exact depth (ray cast at the pixel centre) is nearer: a real object in
// front of the arm hides it.
void composite_rgb(const tars::render::Overlay &ov, const tars::lab::Background &bg,
                   const tars::depth::PixelRays &rays, const tars::depth::ModelDepth &arm,
                   uint8_t *rgb)
{
    cv::Rect roi = ov.roi & cv::Rect(0, 0, bg.width, bg.height);
    for (int v = roi.y; v < roi.y + roi.height; v++) {
        const uint8_t *src = ov.bgra.ptr<uint8_t>(v);
        uint8_t *dst = rgb + static_cast<size_t>(v) * bg.width * 3;
        const uint16_t *gain = bg.gain.data() + static_cast<size_t>(v) * bg.width;
        for (int u = roi.x; u < roi.x + roi.width; u++) {
            const uint8_t *p = src + u * 4;
            unsigned a = p[3];
            if (!a)
                continue;
            const size_t i = static_cast<size_t>(v) * bg.width + u;
            if (bg.object[i]) {
                const cv::Point2f &r = rays.xy[i];
                if (!(arm.depth(r.x, r.y) < bg.depth[i]))
                    continue;
            }
            unsigned g = gain[u], keep = 255 - a;
            uint8_t *d = dst + u * 3;
            d[0] = static_cast<uint8_t>((p[2] * g >> 8) + (d[0] * keep + 127) / 255);
            d[1] = static_cast<uint8_t>((p[1] * g >> 8) + (d[1] * keep + 127) / 255);
            d[2] = static_cast<uint8_t>((p[0] * g >> 8) + (d[2] * keep + 127) / 255);
        }
    }
}

void add_noise(const tars_lab_scene *s, uint32_t sequence, uint8_t *rgb, size_t n)
{
    if (s->noise.empty())
        return;
    // Offset from (seed, sequence): a frame's noise is reproducible, and
    // successive frames differ, as a sensor's do.
    uint64_t x = s->seed + sequence * 0x2545F4914F6CDD1Dull;
    const int8_t *z = s->noise.data() + splitmix64(&x) % kNoiseSlack;
    for (size_t i = 0; i < n; i++) {
        int v = rgb[i] + z[i];
        rgb[i] = static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v);
    }
}

// Paints the printed chessboard over the pixels where the plate is the
// nearest surface (mask id kMaskMarker): ray cast through the lens onto the
// plate's plane, 3x3 samples per pixel, vignetted like the rest. Where the
// arm hides the plate the mask says so and nothing is painted.
void paint_marker(tars_lab_scene *s, const Eigen::Isometry3d &T_base_flange, uint8_t *rgb)
{
    const cv::Mat &mask = s->ov.mask;
    cv::Rect roi = s->ov.roi & cv::Rect(0, 0, s->bg.width, s->bg.height);
    int x0 = roi.x + roi.width, y0 = roi.y + roi.height, x1 = -1, y1 = -1;
    for (int v = roi.y; v < roi.y + roi.height; v++) {
        const uint8_t *m = mask.ptr<uint8_t>(v);
        for (int u = roi.x; u < roi.x + roi.width; u++)
            if (m[u] == kMaskMarker)
                x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, v), y1 = std::max(y1, v);
    }
    if (x1 < 0)
        return;
    const Eigen::Isometry3d T_cam_marker = s->cam.T_camera_base * T_base_flange * s->fm.T_flange_marker;
    cv::Rect box(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    if (!tars::calib::sample_target(s->marker_rays, *s->face, T_cam_marker, box, &s->samples))
        return;
    for (int v = box.y; v < box.y + box.height; v++) {
        const uint8_t *m = mask.ptr<uint8_t>(v);
        for (int u = box.x; u < box.x + box.width; u++) {
            if (m[u] != kMaskMarker)
                continue;
            const auto &t = s->samples[static_cast<size_t>(v) * s->bg.width + u];
            if (t.coverage <= 0)
                continue;
            double g = s->bg.gain[static_cast<size_t>(v) * s->bg.width + u] / 256.0;
            double lit = (kInkBlack + (kInkWhite - kInkBlack) * t.reflectance) * g;
            uint8_t *d = rgb + (static_cast<size_t>(v) * s->bg.width + u) * 3;
            for (int c = 0; c < 3; c++)
                d[c] = static_cast<uint8_t>(std::lround(t.coverage * lit + (1 - t.coverage) * d[c]));
        }
    }
}

} // namespace

extern "C" {

__attribute__((visibility("default"))) tars_lab_scene *
tars_lab_scene_create(const tars_lab_scene_cfg *cfg, char *err, size_t errlen)
{
    std::string why;
    auto fail = [&](const std::string &m) -> tars_lab_scene * {
        std::snprintf(err, errlen, "%s", m.c_str());
        return nullptr;
    };
    if (!cfg || !cfg->calib || !*cfg->calib || !cfg->pose || !*cfg->pose)
        return fail("scene source: calib= and pose= are required (camera_info and pose YAML)");
    if (!cfg->truth || !*cfg->truth)
        return fail(
            "scene source: truth= is required (the controller's truth ring, e.g. /tars-truth)");
    if (cfg->width < 16 || cfg->height < 16)
        return fail("scene source: frame size too small");
    try {
        std::unique_ptr<tars_lab_scene> s(new tars_lab_scene);
        tars::render::CameraModel cam;
        if (!tars::render::load_camera(cfg->calib, cfg->pose, &cam, &why))
            return fail(why);
        s->cam = scaled(cam, static_cast<int>(cfg->width), static_cast<int>(cfg->height));
        if (cfg->scene && *cfg->scene &&
            !tars::render::load_scene_file(cfg->scene, &s->objects, &why))
            return fail(why);
        s->truth_name = cfg->truth;
        if (!tars::lab::make_background(s->cam, s->objects, &s->bg, &why))
            return fail(why);
        if (!tars::depth::make_pixel_rays(s->cam, s->cam.width, s->cam.height, &s->rays, &why))
            return fail(why);
        auto ctx = tars::render::make_osmesa_context(s->cam.width, s->cam.height, &why);
        if (!ctx)
            return fail("scene source: GL context: " + why);
        s->renderer = std::make_unique<tars::render::Renderer>(std::move(ctx));
        s->seed = cfg->seed;
        if (cfg->noise_sigma > 0)
            make_noise(s.get(), static_cast<size_t>(cfg->width) * cfg->height * 3,
                       cfg->noise_sigma);

        // Brushed steel: a neutral, slightly cool grey, opaque and finely
        // tessellated. The objects are static: painted into the background.
        tars::render::DrawStyle steel;
        steel.r = 178, steel.g = 181, steel.b = 186, steel.alpha = 1.0, steel.segments = 50;
        s->items.push_back({&s->arm, steel});
        if (cfg->marker) {
            s->marker = true;
            s->fm = tars::calib::default_flange_marker();
            s->face = std::make_unique<tars::calib::TargetFace>(s->fm.board, s->fm.margin_squares);
            s->marker_rays =
                tars::calib::make_ray_map(s->cam.K, s->cam.dist, s->cam.width, s->cam.height, 3);
        }
        try_open_truth(s.get(), tars_mono_us());
        return s.release();
    } catch (const std::exception &e) {
        return fail(std::string("scene source: ") + e.what());
    }
}

__attribute__((visibility("default"))) int tars_lab_scene_render(tars_lab_scene *s, int64_t t_us,
                                                                 uint32_t sequence, uint8_t *rgb)
{
    const size_t n = s->bg.rgb.size();
    int rc = 0;
    try {
        tars_truth_sample st{};
        rc = truth_at(s, t_us, &st);
        if (rc != 2 && s->last_rc == rc && st.gripper == s->last_gripper &&
            std::equal(st.q, st.q + 6, s->last_q)) {
            // The same state as the last frame: the same pixels before the
            // noise, which is the frame's own.
            std::memcpy(rgb, s->last_clean.data(), n);
            add_noise(s, sequence, rgb, n);
            return rc;
        }
        s->last_rc = -1;
        std::memcpy(rgb, s->bg.rgb.data(), n);
        s->arm = tars::SceneGeometry{};
        if (rc != 2) {
            tars::kin::JointVector q;
            for (int j = 0; j < 6; j++)
                q[j] = st.q[j];
            s->arm = tars::kin::arm_geometry(s->robot, q, st.gripper);
            if (s->marker)
                s->arm.boxes.push_back(tars::calib::marker_plate_box(
                    s->fm, tars::kin::flange_pose(s->robot, q), kMaskMarker));
        }
        std::string why;
        if (rc != 2) {
            s->arm_depth.set(s->arm, s->cam.T_camera_base);
            if (!s->renderer->draw(s->cam, s->items, &s->ov, &why)) {
                rc = -EIO;
            } else {
                composite_rgb(s->ov, s->bg, s->rays, s->arm_depth, rgb);
                if (s->marker) {
                    tars::kin::JointVector q;
                    for (int j = 0; j < 6; j++)
                        q[j] = st.q[j];
                    paint_marker(s, tars::kin::flange_pose(s->robot, q), rgb);
                }
                s->last_clean.assign(rgb, rgb + n);
                std::copy(st.q, st.q + 6, s->last_q);
                s->last_gripper = st.gripper;
                s->last_rc = rc;
            }
        }
    } catch (const std::exception &) {
        rc = -ENOMEM; // a bad_alloc in geometry or rendering: film the room only
        s->last_rc = -1;
    }
    add_noise(s, sequence, rgb, n);
    return rc;
}

__attribute__((visibility("default"))) int tars_lab_scene_truth_at_pose(tars_lab_scene *s,
                                                                        const double q[6],
                                                                        double gripper, float *z,
                                                                        uint8_t *id)
{
    const size_t n = s->bg.depth.size();
    try {
        tars::SceneGeometry arm;
        if (q) {
            tars::kin::JointVector qq;
            for (int j = 0; j < 6; j++)
                qq[j] = q[j];
            arm = tars::kin::arm_geometry(s->robot, qq, gripper);
        }
        tars::depth::ModelDepth md;
        md.set(arm, s->cam.T_camera_base);
        // The objects' ids are not kept by the background: cast them too.
        tars::depth::ModelDepth objects;
        objects.set(s->objects, s->cam.T_camera_base);
        for (size_t i = 0; i < n; i++) {
            const cv::Point2f &r = s->rays.xy[i];
            uint8_t arm_id = 0, obj_id = 0;
            const float za = md.depth(r.x, r.y, &arm_id);
            float zi = s->bg.depth[i];
            if (s->bg.object[i])
                objects.depth(r.x, r.y, &obj_id);
            const bool arm_wins = za < zi;
            if (z)
                z[i] = arm_wins ? za : zi;
            if (id)
                id[i] = arm_wins ? arm_id : obj_id;
        }
    } catch (const std::exception &) {
        return -ENOMEM;
    }
    return 0;
}

__attribute__((visibility("default"))) int tars_lab_scene_truth(tars_lab_scene *s, int64_t t_us,
                                                                float *z, uint8_t *id)
{
    tars_truth_sample st{};
    int rc = truth_at(s, t_us, &st);
    int e = tars_lab_scene_truth_at_pose(s, rc == 2 ? nullptr : st.q, st.gripper, z, id);
    return e < 0 ? e : rc;
}

__attribute__((visibility("default"))) void tars_lab_scene_destroy(tars_lab_scene *s)
{
    delete s;
}

} // extern "C"
