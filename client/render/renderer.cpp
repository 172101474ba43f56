// The renderer draws with legacy fixed-function GL (OSMesa offers a
// compatibility context): the whole job is a few thousand lit triangles with
// one directional light, which the fixed pipeline expresses in ten calls and
// Mesa compiles into the same shaders it would run for our own GLSL.
//
// One pass, two outputs. Each fragment's colour carries a packed record
// instead of a colour:  R = primitive id (the mask label), G = diffuse
// lighting intensity, B = draw item index, A = 255 (covered). The ids and the
// item index go in as the material's EMISSION (R, B; the per-vertex colour
// through glColorMaterial) while the ambient and diffuse terms only touch G,
// so lighting never changes them. The CPU
// then turns the record into the overlay colour through a per-item lookup
// table (see decode()). This halves the GL work compared with a colour pass
// plus a label pass, and the label mask always matches the colour exactly.
#include "render/renderer.hpp"

#include "render/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstring>

namespace tars::render
{

namespace
{

constexpr size_t kMaxItems = 255; // the item index is one byte (B)
constexpr size_t kMaxCachedMaps = 8;

void set_err(std::string *err, const std::string &msg)
{
    if (err)
        *err = msg;
}

double now_ms()
{
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

bool finite3(const Eigen::Vector3d &v)
{
    return v.allFinite();
}

// A primitive's model matrix (unit mesh -> base frame; column-major, as
// glLoadMatrixd wants) and bounding sphere.
struct Placed {
    Eigen::Matrix4d M_base;
    Eigen::Vector3d centre_base;
    double bound_radius;
};

// Conservative pinhole-image box of a bounding sphere: the projections of
// its bounding cube's corners (a perspective projection maps a convex body
// into the convex hull of its corners' images, all in front of the camera).
// False when the cube reaches behind `znear` (caller uses the whole image).
bool sphere_box(const Eigen::Matrix3d &K, const Eigen::Vector3d &c, double R, double znear,
                cv::Rect2d *box)
{
    double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
    for (int k = 0; k < 8; ++k) {
        Eigen::Vector3d p =
            c + R * Eigen::Vector3d((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
        if (p.z() <= znear)
            return false;
        double u = (K(0, 0) * p.x() + K(0, 1) * p.y()) / p.z() + K(0, 2);
        double v = K(1, 1) * p.y() / p.z() + K(1, 2);
        u0 = std::min(u0, u);
        u1 = std::max(u1, u);
        v0 = std::min(v0, v);
        v1 = std::max(v1, v);
    }
    *box = cv::Rect2d(u0, v0, u1 - u0, v1 - v0);
    return true;
}

bool place_cylinder(const Cylinder &c, Placed *p)
{
    Eigen::Vector3d d = c.p1_base - c.p0_base;
    double len = d.norm();
    if (!(len > 1e-9) || !(c.radius > 0.0))
        return false; // degenerate: nothing to draw
    Eigen::Vector3d z = d / len;
    Eigen::Vector3d any =
        std::fabs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    Eigen::Vector3d x = any.cross(z).normalized();
    Eigen::Vector3d y = z.cross(x);
    p->M_base.setIdentity();
    p->M_base.block<3, 1>(0, 0) = x * c.radius;
    p->M_base.block<3, 1>(0, 1) = y * c.radius;
    p->M_base.block<3, 1>(0, 2) = d;
    p->M_base.block<3, 1>(0, 3) = c.p0_base;
    p->centre_base = 0.5 * (c.p0_base + c.p1_base);
    p->bound_radius = std::hypot(0.5 * len, c.radius);
    return true;
}

bool place_box(const Box &b, Placed *p)
{
    if (!(b.size.minCoeff() > 0.0))
        return false;
    p->M_base = b.T_base_box.matrix();
    p->M_base.block<3, 3>(0, 0) = b.T_base_box.linear() * b.size.asDiagonal();
    p->centre_base = b.T_base_box.translation();
    p->bound_radius = 0.5 * b.size.norm();
    return true;
}

bool place_sphere(const Sphere &s, Placed *p)
{
    if (!(s.radius > 0.0))
        return false;
    p->M_base.setIdentity();
    p->M_base.block<3, 3>(0, 0) *= s.radius;
    p->M_base.block<3, 1>(0, 3) = s.centre_base;
    p->centre_base = s.centre_base;
    p->bound_radius = s.radius;
    return true;
}

// Rejects geometry the kinematics should never produce (NaN from a bad
// joint reading) with a message naming the primitive.
bool check_geometry(const SceneGeometry &g, size_t item, std::string *err)
{
    const std::string pre = "draw item " + std::to_string(item) + ": ";
    for (size_t i = 0; i < g.cylinders.size(); ++i) {
        const Cylinder &c = g.cylinders[i];
        if (!finite3(c.p0_base) || !finite3(c.p1_base) || !std::isfinite(c.radius)) {
            set_err(err, pre + "cylinder " + std::to_string(i) + " (id " + std::to_string(c.id) +
                             ") has a non-finite coordinate");
            return false;
        }
    }
    for (size_t i = 0; i < g.boxes.size(); ++i) {
        const Box &b = g.boxes[i];
        if (!b.T_base_box.matrix().allFinite() || !b.size.allFinite()) {
            set_err(err, pre + "box " + std::to_string(i) + " (id " + std::to_string(b.id) +
                             ") has a non-finite coordinate");
            return false;
        }
    }
    for (size_t i = 0; i < g.spheres.size(); ++i) {
        const Sphere &s = g.spheres[i];
        if (!finite3(s.centre_base) || !std::isfinite(s.radius)) {
            set_err(err, pre + "sphere " + std::to_string(i) + " (id " + std::to_string(s.id) +
                             ") has a non-finite coordinate");
            return false;
        }
    }
    return true;
}

// OpenCV-convention projection for GL. Eye space is the OpenCV camera frame
// itself (x right, y down, z forward; clip w = z). A point at pixel (u, v)
// (pixel centres on integers) must land on GL window coordinates
// (u + 0.5, v + 0.5): GL pixel centres sit at half-integers. Window row v
// is memory row v, i.e. the image comes out top-down with no flip (and the
// y mirror makes front faces clockwise in window space).
Eigen::Matrix4d projection(const Eigen::Matrix3d &K, int W, int H, double n, double f)
{
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    P(0, 0) = 2.0 * K(0, 0) / W;
    P(0, 1) = 2.0 * K(0, 1) / W;
    P(0, 2) = 2.0 * (K(0, 2) + 0.5) / W - 1.0;
    P(1, 1) = 2.0 * K(1, 1) / H;
    P(1, 2) = 2.0 * (K(1, 2) + 0.5) / H - 1.0;
    P(2, 2) = (f + n) / (f - n);
    P(2, 3) = -2.0 * f * n / (f - n);
    P(3, 2) = 1.0;
    return P;
}

// Slices for a sphere: enough that the polygon's silhouette stays within
// kSphereTolPx of the true circle at its size on screen, at most
// min(segments, kMaxSphereSlices), at least 8, in steps of 4 (few distinct
// meshes). A 32-slice sphere is 1024 triangles; the PUMA has seven joint
// spheres of a few tens of pixels, and llvmpipe pays per triangle
// (~0.1 us each, before any pixel is shaded), so this is the largest
// single saving in a frame.
constexpr double kSphereTolPx = 0.25;

// Facets of a regular polygon that stays within tol_px of a circle of
// radius r_px on screen, r (1 - cos(pi / n)) <= tol: in steps of 4 (few
// distinct meshes), at least min(8, cap), at most cap.
int facets_within(double r_px, double tol_px, int cap)
{
    int n = 0;
    if (r_px > tol_px)
        n = static_cast<int>(std::ceil(M_PI / std::acos(1.0 - tol_px / r_px)));
    n = (n + 3) / 4 * 4;
    return std::clamp(n, std::min(8, cap), cap);
}

// The focal length that bounds a length's size on screen, and a base-frame
// point's depth (the third row of T_camera_base applied to it).
double screen_focal(const Eigen::Matrix3d &K)
{
    return std::max(std::hypot(K(0, 0), K(0, 1)), K(1, 1));
}
double depth(const Eigen::Matrix4d &T_cb, const Eigen::Vector3d &p_base)
{
    return (T_cb.block<1, 3>(2, 0) * p_base)(0) + T_cb(2, 3);
}

template <typename Job>
int sphere_slices(const Eigen::Matrix3d &K, const Eigen::Matrix4d &T_cb, const Job &j, int segments)
{
    const int cap = std::min(segments, kMaxSphereSlices);
    const double z = depth(T_cb, j.centre_base), R = j.bound_radius;
    if (!(z > 1.5 * R))
        return cap; // near or around the camera: no cheap bound on its size
    // Radius on screen (upper bound: the limb of a sphere at distance z
    // projects at most R / sqrt(z^2 - R^2) in normalized units).
    return facets_within(screen_focal(K) * R / std::sqrt(z * z - R * R), kSphereTolPx, cap);
}

// Facets for a cylinder: as many of `segments` as keep the polygon's
// silhouette within tol_px of the circle (side on or end on) where the
// cylinder is nearest the camera. bench_render's PUMA at ~1.5-2 m: links
// of 12-21 px radius (as bounded here) get 16-24 of the 50 default facets,
// and llvmpipe pays for every triangle (Table 5.2 cases: seg8 1.9, seg50
// 3.5 ms a pair).
template <typename Job>
int cylinder_segments(const Eigen::Matrix3d &K, const Eigen::Matrix4d &T_cb, const Job &j,
                      int segments, double tol_px)
{
    if (!(tol_px > 0))
        return segments;
    // Depth of the nearest point of the bounding sphere, and the radius
    // (the unit cylinder's x axis is scaled by it, see place_cylinder).
    const double z = depth(T_cb, j.centre_base) - j.bound_radius;
    const double R = j.M_base.template block<3, 1>(0, 0).norm();
    if (!(z > 0.05) || !(R > 0))
        return segments; // reaching the camera: no cheap bound on its size
    return facets_within(screen_focal(K) * R / z, tol_px, segments);
}

// Premultiplied BGRA for every lighting intensity of one item.
void build_lut(const DrawStyle &s, uint32_t lut[256])
{
    const double a = std::clamp(s.alpha, 0.0, 1.0);
    const uint32_t A = static_cast<uint32_t>(std::lround(a * 255.0));
    for (int g = 0; g < 256; ++g) {
        double k = a * g / 255.0;
        uint8_t px[4] = {static_cast<uint8_t>(std::lround(s.b * k)),
                         static_cast<uint8_t>(std::lround(s.g * k)),
                         static_cast<uint8_t>(std::lround(s.r * k)), static_cast<uint8_t>(A)};
        std::memcpy(&lut[g], px, 4);
    }
}

// Packed GL record -> premultiplied BGRA overlay + label mask, inside
// `region` only (bgra/mask are already allocated). `rgba` holds the region
// itself, `stride_px` pixels per row.
void decode(const uint8_t *rgba, int stride_px, const cv::Rect &region,
            const std::vector<uint32_t> &luts, cv::Mat *bgra, cv::Mat *mask)
{
    for (int v = region.y; v < region.y + region.height; ++v) {
        const uint8_t *src = rgba + static_cast<size_t>(v - region.y) * stride_px * 4;
        uint32_t *dst = bgra->ptr<uint32_t>(v);
        uint8_t *m = mask->ptr<uint8_t>(v);
        for (int u = region.x; u < region.x + region.width; ++u, src += 4) {
            if (src[3] == 0) {
                dst[u] = 0;
                m[u] = 0;
                continue;
            }
            dst[u] = luts[static_cast<size_t>(src[2]) * 256 + src[1]];
            m[u] = src[0];
        }
    }
}

} // namespace

DrawStyle DrawStyle::actual()
{
    DrawStyle s;
    s.r = 60;
    s.g = 140;
    s.b = 255;
    s.alpha = 0.55;
    return s;
}

DrawStyle DrawStyle::phantom()
{
    DrawStyle s;
    s.r = 255;
    s.g = 150;
    s.b = 30;
    s.alpha = 0.6;
    return s;
}

DrawStyle DrawStyle::scene()
{
    DrawStyle s;
    s.r = 80;
    s.g = 220;
    s.b = 90;
    s.alpha = 0.45;
    return s;
}

// Ghosts are wireframe and faint so that several waypoints can overlap the
// phantom and the video without hiding either; the trail is thin, so it can
// be strong, in a hue no other role uses.
DrawStyle DrawStyle::ghost()
{
    DrawStyle s;
    s.mode = DrawMode::Wire;
    s.r = 190;
    s.g = 225;
    s.b = 255;
    s.alpha = 0.35;
    return s;
}

DrawStyle DrawStyle::trail()
{
    DrawStyle s;
    s.r = 255;
    s.g = 60;
    s.b = 220;
    s.alpha = 0.9;
    s.segments = 8; // a few mm across: 8 facets are round enough
    return s;
}

bool Renderer::MeshKey::operator<(const MeshKey &o) const
{
    if (kind != o.kind)
        return kind < o.kind;
    if (segments != o.segments)
        return segments < o.segments;
    return wire < o.wire;
}

Renderer::Renderer(std::unique_ptr<GlContext> ctx) : ctx_(std::move(ctx)) {}

Renderer::~Renderer() = default;

const IndexedMesh &Renderer::mesh(const MeshKey &key)
{
    auto it = meshes_.find(key);
    if (it != meshes_.end())
        return it->second;
    Mesh m;
    switch (key.kind) {
    case 0:
        m = key.wire ? unit_cylinder_wire(key.segments) : unit_cylinder_solid(key.segments);
        break;
    case 1:
        m = key.wire ? unit_box_wire() : unit_box_solid();
        break;
    default:
        m = key.wire ? unit_sphere_wire(key.segments) : unit_sphere_solid(key.segments);
        break;
    }
    return meshes_.emplace(key, to_indexed(m)).first->second;
}

Renderer::VertexCache &Renderer::vertex_cache(const Eigen::Matrix4d &T_cb)
{
    for (VertexCache &c : vcache_)
        if (std::memcmp(c.T_cb.data(), T_cb.data(), sizeof(double) * 16) == 0)
            return c;
    // A new pose (a moved camera, or a third camera): forget the oldest.
    if (vcache_.size() >= kMaxCachedMaps)
        vcache_.erase(vcache_.begin());
    vcache_.push_back({T_cb, {}});
    return vcache_.back();
}

void Renderer::append_job(const Job &j, const Eigen::Matrix4d &T_cb, size_t item, bool wire,
                          int segments, VertexCacheEntry &slot)
{
    const MeshKey key{j.kind, j.kind == 1 ? 0 : segments, wire};
    const IndexedMesh &m = mesh(key);
    // Unit mesh -> camera frame on the CPU: the few thousand vertices cost
    // microseconds here, while a draw call per primitive (with its matrix
    // and material change) costs llvmpipe a state validation each.
    const Eigen::Matrix4d MV = T_cb * j.M_base;
    const int n = m.vertex_count();
    // Thesis Table 5.4: only the links that moved need their vertices
    // recomputed. A link that did not move has bit-identical M_base, so its
    // MV and its vertices are those of the last draw: copy them.
    const bool hit = !(slot.key < key) && !(key < slot.key) &&
                     std::memcmp(slot.MV.data(), MV.data(), sizeof(double) * 16) == 0;
    if (!hit) {
        slot.key = key;
        slot.MV = MV;
        slot.xyz.resize(static_cast<size_t>(3 * n));
        slot.normal.resize(wire ? 0 : static_cast<size_t>(3 * n));
        const Eigen::Matrix3f A = MV.block<3, 3>(0, 0).cast<float>();
        const Eigen::Vector3f t = MV.block<3, 1>(0, 3).cast<float>();
        // Normals go through the inverse transpose (cylinders, boxes and
        // spheres are scaled, non-uniformly for the first two), then unit
        // length.
        const Eigen::Matrix3f N = MV.block<3, 3>(0, 0).inverse().transpose().cast<float>();
        for (int v = 0; v < n; ++v) {
            const Eigen::Vector3f p = A * Eigen::Map<const Eigen::Vector3f>(&m.xyz[3 * v]) + t;
            std::memcpy(&slot.xyz[static_cast<size_t>(3 * v)], p.data(), 3 * sizeof(float));
            if (!wire) {
                const Eigen::Vector3f q =
                    (N * Eigen::Map<const Eigen::Vector3f>(&m.normal[3 * v])).normalized();
                std::memcpy(&slot.normal[static_cast<size_t>(3 * v)], q.data(), 3 * sizeof(float));
            }
        }
        stats_.vertices_recomputed += n;
    } else {
        stats_.vertices_reused += n;
    }
    // Record colour per vertex: R = id, B = item index (emission through
    // glColorMaterial for solids, the colour itself for wires), G = 255 for
    // wires (full intensity; solids get G from the lighting). Not cached:
    // the same primitive may change id or item between draws.
    const uint8_t rgba[4] = {j.id, static_cast<uint8_t>(wire ? 255 : 0), static_cast<uint8_t>(item),
                             255};
    const unsigned base = static_cast<unsigned>(batch_xyz_.size() / 3);
    batch_xyz_.insert(batch_xyz_.end(), slot.xyz.begin(), slot.xyz.end());
    if (!wire)
        batch_normal_.insert(batch_normal_.end(), slot.normal.begin(), slot.normal.end());
    for (int v = 0; v < n; ++v)
        batch_rgba_.insert(batch_rgba_.end(), rgba, rgba + 4);
    for (unsigned ix : m.index)
        batch_index_.push_back(base + ix);
}

const DistortionMap *Renderer::distortion_map(const CameraModel &cam, std::string *err)
{
    for (auto &e : maps_)
        if (e.first.same_intrinsics(cam))
            return &e.second;
    DistortionMap m;
    if (!build_distortion_map(cam, &m, err))
        return nullptr;
    if (maps_.size() >= kMaxCachedMaps)
        maps_.erase(maps_.begin());
    maps_.emplace_back(cam, std::move(m));
    return &maps_.back().second;
}

bool Renderer::render_pinhole(const CameraModel &cam, const DistortionMap &map,
                              const std::vector<DrawItem> &items, const cv::Rect &region,
                              double znear, double zfar, std::string *err)
{
    const int Wp = map.pinhole_width, Hp = map.pinhole_height;
    if (!ctx_->make_current(err))
        return false;
    const GlFunctions &gl = ctx_->gl();
    // Grow only: a Renderer serving two cameras keeps the larger buffer
    // instead of reallocating every frame.
    bool fresh = !gl_ready_;
    if (Wp > ctx_->width() || Hp > ctx_->height()) {
        if (!ctx_->resize(std::max(Wp, ctx_->width()), std::max(Hp, ctx_->height()), err))
            return false;
        fresh = true;
    }
    if (!gl_ready_) {
        gl.Enable(GL_DEPTH_TEST);
        gl.DepthFunc(GL_LESS);
        gl.Enable(GL_CULL_FACE);
        gl.CullFace(GL_BACK);
        gl.FrontFace(GL_CW); // see projection(): the y mirror flips winding
        // Per-vertex colour is the material emission (R = id, B = item);
        // normals arrive unit length in the camera frame (append_job).
        gl.ColorMaterial(GL_FRONT_AND_BACK, GL_EMISSION);
        gl.Enable(GL_COLOR_MATERIAL);
        gl.EnableClientState(GL_VERTEX_ARRAY);
        gl.EnableClientState(GL_COLOR_ARRAY);
        gl.Disable(GL_DITHER); // the record channels must be exact
        gl.Disable(GL_BLEND);
        gl.ShadeModel(GL_SMOOTH);
        gl.Enable(GL_SCISSOR_TEST);
        gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
        // Ambient 0.3 + diffuse 0.7, both only into G (the intensity).
        const GLfloat scene_ambient[4] = {0.3f, 0.3f, 0.3f, 1.0f};
        gl.LightModelfv(GL_LIGHT_MODEL_AMBIENT, scene_ambient);
        const GLfloat black[4] = {0, 0, 0, 1}, diffuse[4] = {0.7f, 0.7f, 0.7f, 1.0f};
        gl.Lightfv(GL_LIGHT0, GL_AMBIENT, black);
        gl.Lightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
        gl.Lightfv(GL_LIGHT0, GL_SPECULAR, black);
        gl.Enable(GL_LIGHT0);
        const GLfloat mat_ambient[4] = {0, 1, 0, 1}, mat_diffuse[4] = {0, 1, 0, 1};
        gl.Materialfv(GL_FRONT_AND_BACK, GL_AMBIENT, mat_ambient);
        gl.Materialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, mat_diffuse);
        gl.Materialfv(GL_FRONT_AND_BACK, GL_SPECULAR, black);
        gl_ready_ = true;
    }
    if (fresh) {
        // A new drawable starts undefined; frames only clear their own
        // region, so define all of it once.
        gl.Disable(GL_SCISSOR_TEST);
        gl.ClearColor(0, 0, 0, 0);
        gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        gl.Enable(GL_SCISSOR_TEST);
    }
    gl.Viewport(0, 0, Wp, Hp);
    // Window rows are memory rows (see projection()), so the scissor box is
    // the region as is. Clear and draw only there: nothing outside is read.
    gl.Scissor(region.x, region.y, region.width, region.height);
    gl.ClearColor(0, 0, 0, 0);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    gl.MatrixMode(GL_PROJECTION);
    Eigen::Matrix4d P = projection(map.K_pinhole, Wp, Hp, znear, zfar);
    gl.LoadMatrixd(P.data());
    gl.MatrixMode(GL_MODELVIEW);
    gl.LoadIdentity();
    // Directional light from behind the camera and slightly above (y down):
    // faces turned to the viewer are bright, silhouettes darker.
    const GLfloat light_dir[4] = {0.0f, -0.4f, -1.0f, 0.0f};
    gl.Lightfv(GL_LIGHT0, GL_POSITION, light_dir);

    const Eigen::Matrix4d T_cb = cam.T_camera_base.matrix();
    VertexCache &vc = vertex_cache(T_cb);
    if (vc.items.size() < items.size())
        vc.items.resize(items.size());
    for (size_t k = 0; k < items.size(); ++k) {
        const DrawStyle &st = items[k].style;
        const bool wire = st.mode == DrawMode::Wire;
        const int segs = std::clamp(st.segments, kMinSegments, kMaxSegments);
        batch_xyz_.clear();
        batch_normal_.clear();
        batch_rgba_.clear();
        batch_index_.clear();
        std::vector<VertexCacheEntry> &slots = vc.items[k];
        size_t n_prim = 0;
        for (const Job &j : jobs_) {
            if (j.item != k)
                continue;
            if (slots.size() <= n_prim)
                slots.emplace_back();
            append_job(j, T_cb, k, wire,
                       j.kind == 2 ? sphere_slices(map.K_pinhole, T_cb, j, segs)
                       : j.kind == 0
                           ? cylinder_segments(map.K_pinhole, T_cb, j, segs, st.facet_tol_px)
                           : segs,
                       slots[n_prim++]);
        }
        if (batch_index_.empty())
            continue;
        if (wire) {
            gl.Disable(GL_LIGHTING);
            gl.DisableClientState(GL_NORMAL_ARRAY);
            gl.LineWidth(std::max(1.0f, st.line_width));
        } else {
            gl.Enable(GL_LIGHTING);
            gl.EnableClientState(GL_NORMAL_ARRAY);
            gl.NormalPointer(GL_FLOAT, 0, batch_normal_.data());
        }
        gl.VertexPointer(3, GL_FLOAT, 0, batch_xyz_.data());
        gl.ColorPointer(4, GL_UNSIGNED_BYTE, 0, batch_rgba_.data());
        gl.DrawElements(wire ? GL_LINES : GL_TRIANGLES, static_cast<GLsizei>(batch_index_.size()),
                        GL_UNSIGNED_INT, batch_index_.data());
    }
    return true;
}

bool Renderer::draw(const CameraModel &cam, const std::vector<DrawItem> &items, Overlay *out,
                    std::string *err)
{
    if (items.size() > kMaxItems) {
        set_err(err, "draw: " + std::to_string(items.size()) + " items, at most " +
                         std::to_string(kMaxItems) + " per overlay");
        return false;
    }
    for (size_t k = 0; k < items.size(); ++k) {
        if (!items[k].geometry) {
            set_err(err, "draw item " + std::to_string(k) + ": no geometry");
            return false;
        }
        if (!check_geometry(*items[k].geometry, k, err))
            return false;
    }
    if (!cam.T_camera_base.matrix().allFinite()) {
        set_err(err, cam.info_path + ": T_camera_base is not finite");
        return false;
    }
    const DistortionMap *map = distortion_map(cam, err);
    if (!map)
        return false;

    double t0 = now_ms();
    stats_ = FrameStats();
    // Outside its roi an Overlay is zero (its contract), so a reused overlay
    // of the right size needs only its old roi cleared: the new one is
    // written in full below. A fresh one (or the default roi) is cleared whole.
    const cv::Rect image(0, 0, cam.width, cam.height);
    if (out->bgra.size() == image.size() && out->bgra.type() == CV_8UC4 &&
        out->mask.size() == image.size() && out->mask.type() == CV_8U) {
        const cv::Rect old = out->roi & image;
        if (!old.empty()) {
            out->bgra(old).setTo(cv::Scalar::all(0));
            out->mask(old).setTo(cv::Scalar::all(0));
        }
    } else {
        out->bgra.create(cam.height, cam.width, CV_8UC4);
        out->mask.create(cam.height, cam.width, CV_8U);
        out->bgra.setTo(cv::Scalar::all(0));
        out->mask.setTo(cv::Scalar::all(0));
    }
    out->roi = cv::Rect();
    double t1 = now_ms();
    stats_.clear_ms = t1 - t0;

    // Place everything once; fit near/far to the bounding spheres in the
    // camera frame so the 24-bit depth buffer is spent where the geometry is.
    jobs_.clear();
    const Eigen::Isometry3d &T = cam.T_camera_base;
    double zmin = INFINITY, zmax = -INFINITY;
    float max_line = 1.0f;
    for (size_t k = 0; k < items.size(); ++k) {
        const SceneGeometry &g = *items[k].geometry;
        if (items[k].style.mode == DrawMode::Wire)
            max_line = std::max(max_line, items[k].style.line_width);
        auto add = [&](bool ok, const Placed &p, int kind, uint8_t id) {
            if (!ok)
                return;
            double z = (T * p.centre_base).z();
            zmin = std::min(zmin, z - p.bound_radius);
            zmax = std::max(zmax, z + p.bound_radius);
            jobs_.push_back({p.M_base, p.centre_base, p.bound_radius, kind, id, k});
        };
        Placed p;
        for (const Cylinder &c : g.cylinders)
            add(place_cylinder(c, &p), p, 0, c.id);
        for (const Box &b : g.boxes)
            add(place_box(b, &p), p, 1, b.id);
        for (const Sphere &s : g.spheres)
            add(place_sphere(s, &p), p, 2, s.id);
    }
    if (jobs_.empty() || zmax <= 1e-6)
        return true; // nothing in front of the camera
    const double zfar = zmax * 1.001 + 1e-6;
    const double znear = std::max(zmin * 0.999, zfar * 1e-4);

    // Region of interest in the pinhole render, then the output tiles that
    // read from it and the pinhole pixels those tiles read.
    const cv::Rect pin_full(0, 0, map->pinhole_width, map->pinhole_height);
    cv::Rect2d content;
    bool all = false;
    for (size_t i = 0; i < jobs_.size() && !all; ++i) {
        cv::Rect2d b;
        if (!sphere_box(map->K_pinhole, T * jobs_[i].centre_base, jobs_[i].bound_radius, znear, &b))
            all = true;
        else
            content = i == 0 ? b : (content | b);
    }
    cv::Rect content_px = pin_full;
    if (!all) {
        const double pad = 2.0 + max_line;
        content_px = cv::Rect(static_cast<int>(std::floor(content.x - pad)),
                              static_cast<int>(std::floor(content.y - pad)),
                              static_cast<int>(std::ceil(content.width + 2 * pad)) + 1,
                              static_cast<int>(std::ceil(content.height + 2 * pad)) + 1) &
                     pin_full;
    }
    if (content_px.empty())
        return true;
    cv::Rect roi, src;
    const int Tl = DistortionMap::kTile;
    for (int ty = 0; ty < map->tiles_y; ++ty)
        for (int tx = 0; tx < map->tiles_x; ++tx) {
            const cv::Rect &ts = map->tile_src[static_cast<size_t>(ty) * map->tiles_x + tx];
            if ((ts & content_px).empty())
                continue;
            cv::Rect tile(tx * Tl, ty * Tl, Tl, Tl);
            roi = roi.empty() ? tile : (roi | tile);
        }
    roi &= cv::Rect(0, 0, cam.width, cam.height);
    if (roi.empty())
        return true; // in front of the camera but outside its view
    // The ROI is a bounding box, so it also holds tiles that see no content;
    // their reads must be covered (cleared) too.
    for (int ty = roi.y / Tl; ty * Tl < roi.y + roi.height; ++ty)
        for (int tx = roi.x / Tl; tx * Tl < roi.x + roi.width; ++tx) {
            const cv::Rect &ts = map->tile_src[static_cast<size_t>(ty) * map->tiles_x + tx];
            if (!ts.empty())
                src = src.empty() ? ts : (src | ts);
        }
    if (map->identity)
        src = roi; // the render is the output image
    if (src.empty())
        return true;

    if (!render_pinhole(cam, *map, items, src, znear, zfar, err))
        return false;
    double t2 = now_ms();
    stats_.gl_ms = t2 - t1;
    int stride = 0;
    const uint8_t *px = ctx_->read_pixels(src.x, src.y, src.width, src.height, &stride, err);
    if (!px)
        return false;
    double t3 = now_ms();
    stats_.read_ms = t3 - t2;
    stats_.roi = roi;
    stats_.src = src;

    luts_.resize(items.size() * 256);
    for (size_t k = 0; k < items.size(); ++k)
        build_lut(items[k].style, &luts_[k * 256]);

    out->roi = roi;
    if (map->identity) {
        decode(px, stride, roi, luts_, &out->bgra, &out->mask);
        stats_.warp_ms = now_ms() - t3;
        return true;
    }
    // Decode and distortion warp in one pass over the ROI (its map entries
    // read only inside `src`: tile_src), see warp_record().
    warp_record(*map, px, stride, src, luts_.data(), roi, &out->bgra, &out->mask);
    stats_.warp_ms = now_ms() - t3;
    return true;
}

bool Renderer::draw(const CameraModel &cam, const SceneGeometry &geometry, const DrawStyle &style,
                    Overlay *out, std::string *err)
{
    return draw(cam, std::vector<DrawItem>{{&geometry, style}}, out, err);
}

} // namespace tars::render
