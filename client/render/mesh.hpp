// Unit meshes of the three primitives, built once on the CPU and cached by
// the renderer, which scales/rotates/translates them into the camera frame
// each frame and draws all of an item's primitives with one call.
//
//   cylinder: radius 1 around +z, from z = 0 to z = 1. Sides are one
//             triangle strip, each cap a triangle fan (thesis §3.4: the
//             most vertex-economical primitives); `segments` facets.
//   box:      the cube [-0.5, 0.5]^3 (12 triangles).
//   sphere:   radius 1, min(segments, kMaxSphereSlices) slices and half as
//             many stacks, one strip per stack. Joint spheres are small on
//             screen; 100 x 50 facets each would cost more than all the
//             cylinders for no visible gain. The renderer asks for fewer
//             still when a sphere is small on screen (renderer.cpp,
//             sphere_slices()).
// Solid meshes have outward normals and counter-clockwise front faces (seen
// from outside, in a right-handed frame). Wire meshes are the visible edges
// (rings, generators, meridians), not the triangle diagonals.
#pragma once

#include <vector>

namespace tars::render
{

enum class Prim { Triangles, TriangleStrip, TriangleFan, Lines, LineLoop, LineStrip };

struct MeshPart {
    Prim prim;
    int first; // first vertex
    int count; // vertex count
};

struct Mesh {
    std::vector<float> xyz;    // 3 per vertex
    std::vector<float> normal; // 3 per vertex (empty for wire meshes)
    std::vector<MeshPart> parts;
    int vertex_count() const
    {
        return static_cast<int>(xyz.size() / 3);
    }
};

// The same mesh as one list of triangles (solid) or line segments (wire),
// indexing its vertices: lets the renderer draw every primitive of an item
// with one glDrawElements instead of one draw per strip/fan/loop.
struct IndexedMesh {
    std::vector<float> xyz;
    std::vector<float> normal;   // empty for wire meshes
    std::vector<unsigned> index; // 3 per triangle, or 2 per line segment
    bool lines = false;
    int vertex_count() const
    {
        return static_cast<int>(xyz.size() / 3);
    }
};

// Strips and fans -> triangles (keeping GL's winding), loops and strips ->
// segments. A mesh mixing triangles and lines is not produced by this file.
IndexedMesh to_indexed(const Mesh &m);

constexpr int kMinSegments = 3;
constexpr int kMaxSegments = 1024;
constexpr int kMaxSphereSlices = 32;

Mesh unit_cylinder_solid(int segments);
Mesh unit_cylinder_wire(int segments);
Mesh unit_box_solid();
Mesh unit_box_wire();
Mesh unit_sphere_solid(int segments);
Mesh unit_sphere_wire(int segments);

} // namespace tars::render
