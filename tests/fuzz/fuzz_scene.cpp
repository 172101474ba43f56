// libFuzzer target for scene files (client/render/scene_file; make fuzz):
// the obstacles and targets tars-render --scene and the client load.
//
// Properties (abort() on violation): no out-of-bounds access, UB or escaping
// exception (ASan/UBSan); a scene that loads has ids in 8..255, each used
// once, and finite, positive sizes and radii, finite positions and rigid box
// poses; a refusal says why.
#include "fuzz_file.h"
#include "render/scene_file.hpp"

#include <cmath>
#include <cstdlib>
#include <set>

namespace
{

void check_id(std::set<int> *seen, uint8_t id)
{
    if (id < 8 || !seen->insert(id).second)
        std::abort();
}

bool positive(double v)
{
    return std::isfinite(v) && v > 0;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    tars::SceneGeometry g;
    std::string err;
    if (!tars::render::load_scene_file(fuzz_file(data, len), &g, &err)) {
        if (err.empty() || !g.cylinders.empty() || !g.boxes.empty() || !g.spheres.empty())
            std::abort(); // *out untouched on failure, and a reason given
        return 0;
    }
    std::set<int> seen;
    for (const auto &s : g.spheres) {
        check_id(&seen, s.id);
        if (!positive(s.radius) || !s.centre_base.allFinite())
            std::abort();
    }
    for (const auto &c : g.cylinders) {
        check_id(&seen, c.id);
        if (!positive(c.radius) || !c.p0_base.allFinite() || !c.p1_base.allFinite())
            std::abort();
    }
    for (const auto &b : g.boxes) {
        check_id(&seen, b.id);
        const Eigen::Matrix3d R = b.T_base_box.linear();
        if (!positive(b.size.x()) || !positive(b.size.y()) || !positive(b.size.z()) ||
            !b.T_base_box.matrix().allFinite() ||
            !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9))
            std::abort();
    }
    return 0;
}
