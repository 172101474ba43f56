// libFuzzer target for robot description files (client/kin; make fuzz):
// a DH-table YAML (load_robot_yaml; fuzz_robot) or a URDF
// (load_robot_urdf; fuzz_urdf, built from this file with FUZZ_URDF), from
// text as load_robot_file passes it on.
//
// Properties (abort() on violation): no out-of-bounds access, UB or escaping
// exception (ASan/UBSan), and libFuzzer's -timeout bounds the time a file
// may take; a model that loads has 6 joints with finite limits min < max and
// positive speed and acceleration limits, positive finite link radii, and
// finite forward kinematics at the middle of its range and at both limits;
// the closed-form inverse of that pose, when the model has one, finds only
// finite solutions; a refusal says why.
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/robot_model.hpp"

#include <cmath>
#include <cstdlib>
#include <string>

using namespace tars::kin;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    const std::string text(reinterpret_cast<const char *>(data), len);
    std::string err;
#ifdef FUZZ_URDF
    std::optional<RobotModel> m = load_robot_urdf(text, "fuzz.urdf", UrdfOptions{}, &err);
#else
    std::optional<RobotModel> m = load_robot_yaml(text, "fuzz.yaml", &err);
#endif
    if (!m) {
        if (err.empty())
            std::abort();
        return 0;
    }
    JointVector mid, lo, hi;
    for (int i = 0; i < kJoints; i++) {
        const JointLimits &l = m->limits(i);
        if (!std::isfinite(l.min) || !std::isfinite(l.max) || !(l.min < l.max) ||
            !(std::isfinite(l.vel_max) && l.vel_max > 0) ||
            !(std::isfinite(l.acc_max) && l.acc_max > 0) ||
            !(std::isfinite(m->link_radius(i)) && m->link_radius(i) > 0))
            std::abort();
        mid[i] = 0.5 * (l.min + l.max);
        lo[i] = l.min;
        hi[i] = l.max;
    }
    for (const JointVector *q : {&mid, &lo, &hi})
        for (const Eigen::Isometry3d &T : link_frames(*m, *q))
            if (!T.matrix().allFinite())
                std::abort();
    if (m->ik_structure() == IkStructure::kPumaType) {
        const IkResult r = ik_analytic(*m, flange_pose(*m, mid) * m->T_flange_tool(), mid);
        for (int k = 0; k < r.count; k++)
            if (!r.solutions[static_cast<size_t>(k)].q.allFinite())
                std::abort();
    }
    return 0;
}
