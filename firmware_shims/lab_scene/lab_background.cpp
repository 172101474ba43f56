// Floor, walls and vignetting of the filmed lab (lab_background.hpp).
//
// The room, in the robot base frame (metres, z up, the base on the floor):
//   floor  z = 0, a 0.3 m checkerboard of two wood tones with grain, a soft
//          contact shadow around the pedestal and a ceiling-lamp falloff;
//   walls  x = kWallX (behind the robot as the lab cameras see it) and
//          y = kWallY (to its left), sage-green panels with seams and a dark
//          green skirting board, up to kWallTop; above that a dark blue
//          ceiling.
// Every colour keeps a clear chroma (max - min channel) at every brightness,
// and so does every blend of two neighbours (edge pixels are averages): the
// arm is grey, so "low chroma" is how a test (or a person) tells arm from
// room even through noise. Hence green walls and not blue ones: blue and the
// wood's orange are complementary, and their edge pixels average to grey. The arm and scene objects
// are drawn over this per frame by lab_scene.cpp.
#include "lab_background.hpp"

#include "depth/raycast.hpp"
#include "render/distortion_map.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace tars::lab
{
namespace
{

constexpr double kWallX = -1.6;
constexpr double kWallY = 2.2;
constexpr double kWallTop = 2.6;
constexpr double kTile = 0.3;

struct Rgb {
    double r, g, b;
};

// Deterministic value noise in [0, 1) for integer lattice cells: the grain
// must look the same in every run and both eyes (it is part of the room).
double hash01(int64_t x, int64_t y, uint64_t salt)
{
    uint64_t h = static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                 static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^ salt;
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

Rgb floor_colour(double x, double y)
{
    int64_t ix = static_cast<int64_t>(std::floor(x / kTile));
    int64_t iy = static_cast<int64_t>(std::floor(y / kTile));
    bool dark = ((ix + iy) & 1) != 0;
    Rgb c = dark ? Rgb{118, 80, 46} : Rgb{170, 122, 72};
    // Each tile its own shade, plus a grain of 1 cm x 4 cm streaks along x.
    double tile = 0.92 + 0.16 * hash01(ix, iy, 1);
    double grain = 0.94 + 0.12 * hash01(static_cast<int64_t>(std::floor(x / 0.04)),
                                        static_cast<int64_t>(std::floor(y / 0.01)), 2);
    double r = std::hypot(x, y);
    double contact = 1.0 - 0.25 * std::exp(-(r * r) / (0.35 * 0.35)); // under the pedestal
    double lamp = 0.78 + 0.22 * std::exp(-(r * r) / (2.2 * 2.2));
    double k = tile * grain * contact * lamp;
    return {c.r * k, c.g * k, c.b * k};
}

// s runs along the wall (m), z is the height.
Rgb wall_colour(double s, double z)
{
    if (z < 0.12)
        return {40, 84, 52}; // skirting board
    double seam = std::fabs(s - std::round(s / 1.2) * 1.2);
    double k = 0.85 + 0.15 * (z / kWallTop); // brighter towards the lamp height
    if (seam < 0.008)
        k *= 0.7;
    k *= 0.97 + 0.06 * hash01(static_cast<int64_t>(std::floor(s / 1.2)), 7, 3);
    return {72 * k, 128 * k, 104 * k};
}

// Paint of a static object, by its id modulo 4: red-orange, yellow, teal,
// magenta. Strong chroma in every shade, and in the average of any two of
// them or of one with the room (edge pixels): the arm is told from the room
// by its lack of chroma (docs/lab_scene.md).
Rgb paint(uint8_t id)
{
    static const Rgb kPaints[4] = {{200, 70, 40}, {205, 160, 40}, {30, 150, 150}, {170, 60, 150}};
    return kPaints[id % 4];
}

// Value noise on a 3D lattice of `cell` m, in [0, 1): the objects' print,
// the same in both eyes (it is on the surface, not in the image).
double lattice(const Eigen::Vector3d &p, double cell, uint64_t salt)
{
    return hash01(static_cast<int64_t>(std::floor(p.x() / cell)) * 73856093 ^
                      static_cast<int64_t>(std::floor(p.z() / cell)) * 19349663,
                  static_cast<int64_t>(std::floor(p.y() / cell)), salt);
}

Rgb object_colour(const tars::depth::RayHit &h, const Eigen::Vector3d &p, const Eigen::Vector3d &d)
{
    Rgb c = paint(h.id);
    // A coarse and a fine print (1.6 cm and 5 mm cells): texture at the
    // scales the matcher sees at half and at full resolution.
    double tex = 0.62 + 0.28 * lattice(p, 0.016, 11 + h.id) + 0.2 * lattice(p, 0.005, 29 + h.id);
    // Lambert under the ceiling lamp plus ambient; the normal faces the ray.
    Eigen::Vector3d n = h.normal.dot(d) > 0 ? -h.normal : h.normal;
    const Eigen::Vector3d lamp = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
    double k = tex * (0.55 + 0.45 * std::max(0.0, n.dot(lamp)));
    return {c.r * k, c.g * k, c.b * k};
}

// What the ray o + t d hits first; *t_hit its parameter t (+inf: nothing).
Rgb trace(const Eigen::Vector3d &o, const Eigen::Vector3d &d, const SceneGeometry &objects,
          double *t_hit, bool *is_object)
{
    double best = 1e30;
    Rgb c{48, 58, 88}; // ceiling / far away
    *is_object = false;
    if (d.z() < 0) {
        double t = -o.z() / d.z();
        Eigen::Vector3d p = o + t * d;
        if (t > 0 && p.x() > kWallX && p.y() < kWallY) {
            best = t;
            c = floor_colour(p.x(), p.y());
        }
    }
    if (d.x() < 0) {
        double t = (kWallX - o.x()) / d.x();
        Eigen::Vector3d p = o + t * d;
        if (t > 0 && t < best && p.z() >= 0 && p.z() <= kWallTop && p.y() <= kWallY) {
            best = t;
            c = wall_colour(p.y(), p.z());
        }
    }
    if (d.y() > 0) {
        double t = (kWallY - o.y()) / d.y();
        Eigen::Vector3d p = o + t * d;
        if (t > 0 && t < best && p.z() >= 0 && p.z() <= kWallTop && p.x() >= kWallX) {
            best = t;
            c = wall_colour(p.x(), p.z());
        }
    }
    const tars::depth::RayHit h = tars::depth::ray_scene(objects, o, d);
    if (h.t < best) {
        best = h.t;
        c = object_colour(h, o + h.t * d, d);
        *is_object = true;
    }
    *t_hit = best < 1e30 ? best : INFINITY;
    return c;
}

} // namespace

bool make_background(const render::CameraModel &cam, const SceneGeometry &objects, Background *out,
                     std::string *err)
{
    const int w = cam.width, h = cam.height;
    if (w <= 0 || h <= 0) {
        *err = cam.info_path + ": image size: not positive";
        return false;
    }
    // Sub-pixel sample positions (2x2 per pixel), as normalized *distorted*
    // coordinates: K^-1 with skew, as the renderer does.
    const Eigen::Matrix3d Kinv = cam.K.inverse();
    // Five per pixel: four sub-pixel samples and (last) the centre, whose
    // ray gives the pixel's depth.
    std::vector<cv::Point2d> pts(static_cast<size_t>(w) * h * 5);
    size_t n = 0;
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++)
            for (int s = 0; s < 5; s++) {
                Eigen::Vector3d p = s == 4
                                        ? Kinv * Eigen::Vector3d(u, v, 1.0)
                                        : Kinv * Eigen::Vector3d(u + ((s & 1) ? 0.25 : -0.25),
                                                                 v + ((s & 2) ? 0.25 : -0.25), 1.0);
                pts[n++] = {p.x() / p.z(), p.y() / p.z()};
            }
    // Converged (1e-12): with OpenCV's default 5 iterations the floor seams
    // would not meet the overlay in the corners.
    std::vector<cv::Point2d> und;
    if (!tars::render::undistort_normalized(cam, pts, 50, &und, err))
        return false;
    const Eigen::Isometry3d T_base_camera = cam.T_camera_base.inverse();
    const Eigen::Vector3d o = T_base_camera.translation();
    const Eigen::Matrix3d R = T_base_camera.linear();

    out->width = w;
    out->height = h;
    out->rgb.assign(static_cast<size_t>(w) * h * 3, 0);
    out->gain.assign(static_cast<size_t>(w) * h, 256);
    out->depth.assign(static_cast<size_t>(w) * h, INFINITY);
    out->object.assign(static_cast<size_t>(w) * h, 0);
    const double cx = cam.K(0, 2), cy = cam.K(1, 2);
    const double r_corner = std::hypot(std::max(cx, w - cx), std::max(cy, h - cy));
    n = 0;
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            Rgb acc{0, 0, 0};
            double t;
            bool obj;
            for (int s = 0; s < 4; s++, n++) {
                Eigen::Vector3d d = R * Eigen::Vector3d(und[n].x, und[n].y, 1.0);
                Rgb c = trace(o, d.normalized(), objects, &t, &obj);
                acc.r += c.r;
                acc.g += c.g;
                acc.b += c.b;
            }
            {
                // The centre: camera z = t along the ray (x, y, 1).
                Eigen::Vector3d d = R * Eigen::Vector3d(und[n].x, und[n].y, 1.0);
                n++;
                trace(o, d, objects, &t, &obj);
                out->depth[static_cast<size_t>(v) * w + u] = static_cast<float>(t);
                out->object[static_cast<size_t>(v) * w + u] = obj;
            }
            // Vignetting: a lens's cos^4-like falloff, mild (0.82 in the
            // corners), so it reads as optics and not as a dark room.
            double rr = std::hypot(u - cx, v - cy) / r_corner;
            double g = 1.0 - 0.18 * rr * rr;
            size_t i = static_cast<size_t>(v) * w + u;
            out->gain[i] = static_cast<uint16_t>(std::lround(g * 256.0));
            const double k = g / 4.0;
            out->rgb[i * 3 + 0] = static_cast<uint8_t>(std::clamp(acc.r * k, 0.0, 255.0));
            out->rgb[i * 3 + 1] = static_cast<uint8_t>(std::clamp(acc.g * k, 0.0, 255.0));
            out->rgb[i * 3 + 2] = static_cast<uint8_t>(std::clamp(acc.b * k, 0.0, 255.0));
        }
    return true;
}

} // namespace tars::lab
