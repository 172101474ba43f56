#include "render/mesh.hpp"

#include <algorithm>
#include <cmath>

namespace tars::render
{

namespace
{

void vtx(Mesh *m, double x, double y, double z, double nx, double ny, double nz)
{
    m->xyz.insert(m->xyz.end(), {float(x), float(y), float(z)});
    m->normal.insert(m->normal.end(), {float(nx), float(ny), float(nz)});
}

void pt(Mesh *m, double x, double y, double z)
{
    m->xyz.insert(m->xyz.end(), {float(x), float(y), float(z)});
}

// Starts a part at the current vertex count; end_part() closes it.
void begin_part(Mesh *m, Prim p)
{
    m->parts.push_back({p, m->vertex_count(), 0});
}
void end_part(Mesh *m)
{
    m->parts.back().count = m->vertex_count() - m->parts.back().first;
}

int clamp_segments(int s)
{
    return std::clamp(s, kMinSegments, kMaxSegments);
}

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kPi = 3.1415926535897932384626433832795;

} // namespace

Mesh unit_cylinder_solid(int segments)
{
    const int n = clamp_segments(segments);
    Mesh m;
    // Sides: top, bottom, top, bottom... with the angle increasing. Seen from
    // outside, (top_i, bottom_i, top_i+1) is counter-clockwise.
    begin_part(&m, Prim::TriangleStrip);
    for (int i = 0; i <= n; ++i) {
        double a = kTwoPi * (i % n) / n, c = std::cos(a), s = std::sin(a);
        vtx(&m, c, s, 1.0, c, s, 0.0);
        vtx(&m, c, s, 0.0, c, s, 0.0);
    }
    end_part(&m);
    // Top cap (z = 1, normal +z): angle increasing is counter-clockwise seen
    // from above.
    begin_part(&m, Prim::TriangleFan);
    vtx(&m, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0);
    for (int i = 0; i <= n; ++i) {
        double a = kTwoPi * (i % n) / n;
        vtx(&m, std::cos(a), std::sin(a), 1.0, 0.0, 0.0, 1.0);
    }
    end_part(&m);
    // Bottom cap (z = 0, normal -z): angle decreasing.
    begin_part(&m, Prim::TriangleFan);
    vtx(&m, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    for (int i = n; i >= 0; --i) {
        double a = kTwoPi * (i % n) / n;
        vtx(&m, std::cos(a), std::sin(a), 0.0, 0.0, 0.0, -1.0);
    }
    end_part(&m);
    return m;
}

Mesh unit_cylinder_wire(int segments)
{
    const int n = clamp_segments(segments);
    Mesh m;
    for (double z : {0.0, 1.0}) {
        begin_part(&m, Prim::LineLoop);
        for (int i = 0; i < n; ++i) {
            double a = kTwoPi * i / n;
            pt(&m, std::cos(a), std::sin(a), z);
        }
        end_part(&m);
    }
    // Generators: every facet edge would turn a 100-segment cylinder into a
    // solid smear at 640x480, so draw at most 16 of them.
    const int step = std::max(1, n / 16);
    begin_part(&m, Prim::Lines);
    for (int i = 0; i < n; i += step) {
        double a = kTwoPi * i / n;
        pt(&m, std::cos(a), std::sin(a), 0.0);
        pt(&m, std::cos(a), std::sin(a), 1.0);
    }
    end_part(&m);
    return m;
}

Mesh unit_box_solid()
{
    Mesh m;
    // Each face: normal n and in-plane axes u, v with u x v = n, so the
    // corners -u-v, +u-v, +u+v, -u+v run counter-clockwise seen from outside.
    struct Face {
        double n[3], u[3], v[3];
    };
    const Face faces[6] = {
        {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
        {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
        {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}},
    };
    begin_part(&m, Prim::Triangles);
    for (const Face &f : faces) {
        const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
        for (int k : {0, 1, 2, 0, 2, 3}) {
            double p[3];
            for (int a = 0; a < 3; ++a)
                p[a] = 0.5 * (f.n[a] + su[k] * f.u[a] + sv[k] * f.v[a]);
            vtx(&m, p[0], p[1], p[2], f.n[0], f.n[1], f.n[2]);
        }
    }
    end_part(&m);
    return m;
}

Mesh unit_box_wire()
{
    Mesh m;
    begin_part(&m, Prim::Lines);
    // The 12 edges: for each axis, the 4 edges parallel to it.
    for (int axis = 0; axis < 3; ++axis) {
        for (int k = 0; k < 4; ++k) {
            double a = (k & 1) ? 0.5 : -0.5, b = (k & 2) ? 0.5 : -0.5;
            for (double t : {-0.5, 0.5}) {
                double p[3];
                p[axis] = t;
                p[(axis + 1) % 3] = a;
                p[(axis + 2) % 3] = b;
                pt(&m, p[0], p[1], p[2]);
            }
        }
    }
    end_part(&m);
    return m;
}

Mesh unit_sphere_solid(int segments)
{
    const int n = std::min(clamp_segments(segments), kMaxSphereSlices);
    const int stacks = std::max(2, n / 2);
    Mesh m;
    // One strip per stack, upper ring first: same winding argument as the
    // cylinder sides (upper_i, lower_i, upper_i+1 is counter-clockwise).
    for (int j = 0; j < stacks; ++j) {
        double t0 = kPi * j / stacks, t1 = kPi * (j + 1) / stacks;
        begin_part(&m, Prim::TriangleStrip);
        for (int i = 0; i <= n; ++i) {
            double a = kTwoPi * (i % n) / n, c = std::cos(a), s = std::sin(a);
            double x0 = std::sin(t0) * c, y0 = std::sin(t0) * s, z0 = std::cos(t0);
            double x1 = std::sin(t1) * c, y1 = std::sin(t1) * s, z1 = std::cos(t1);
            vtx(&m, x0, y0, z0, x0, y0, z0);
            vtx(&m, x1, y1, z1, x1, y1, z1);
        }
        end_part(&m);
    }
    return m;
}

Mesh unit_sphere_wire(int segments)
{
    const int n = std::min(clamp_segments(segments), kMaxSphereSlices);
    // A few rings and meridians read as a sphere; all n would fill it in.
    const int rings = std::min(6, std::max(2, n / 4));
    const int meridians = std::min(8, std::max(3, n / 2));
    Mesh m;
    for (int j = 1; j < rings; ++j) {
        double t = kPi * j / rings;
        begin_part(&m, Prim::LineLoop);
        for (int i = 0; i < n; ++i) {
            double a = kTwoPi * i / n;
            pt(&m, std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
        }
        end_part(&m);
    }
    for (int k = 0; k < meridians; ++k) {
        double a = kPi * k / meridians; // a full great circle per meridian
        begin_part(&m, Prim::LineLoop);
        for (int i = 0; i < n; ++i) {
            double t = kTwoPi * i / n;
            pt(&m, std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
        }
        end_part(&m);
    }
    return m;
}

IndexedMesh to_indexed(const Mesh &m)
{
    IndexedMesh out;
    out.xyz = m.xyz;
    out.normal = m.normal;
    std::vector<unsigned> &ix = out.index;
    for (const MeshPart &p : m.parts) {
        const unsigned f = static_cast<unsigned>(p.first);
        const unsigned n = static_cast<unsigned>(p.count);
        switch (p.prim) {
        case Prim::Triangles:
            for (unsigned i = 0; i + 2 < n; i += 3)
                ix.insert(ix.end(), {f + i, f + i + 1, f + i + 2});
            break;
        case Prim::TriangleStrip:
            // GL swaps the first two vertices of every odd triangle so that
            // all of a strip's triangles keep one winding.
            for (unsigned i = 0; i + 2 < n; ++i) {
                if (i % 2 == 0)
                    ix.insert(ix.end(), {f + i, f + i + 1, f + i + 2});
                else
                    ix.insert(ix.end(), {f + i + 1, f + i, f + i + 2});
            }
            break;
        case Prim::TriangleFan:
            for (unsigned i = 1; i + 1 < n; ++i)
                ix.insert(ix.end(), {f, f + i, f + i + 1});
            break;
        case Prim::Lines:
            out.lines = true;
            for (unsigned i = 0; i + 1 < n; i += 2)
                ix.insert(ix.end(), {f + i, f + i + 1});
            break;
        case Prim::LineStrip:
        case Prim::LineLoop:
            out.lines = true;
            for (unsigned i = 0; i + 1 < n; ++i)
                ix.insert(ix.end(), {f + i, f + i + 1});
            if (p.prim == Prim::LineLoop && n > 2)
                ix.insert(ix.end(), {f + n - 1, f});
            break;
        }
    }
    return out;
}

} // namespace tars::render
