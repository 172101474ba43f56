// Numeric inverse (damped least squares) for arms without a closed form, and
// solve_ik(), the single entry point the jog commands use.
//
// Levenberg-Marquardt with adaptive damping: a step is kept only when it
// lowers the pose error, so the iteration can stall but never diverge, and
// the step size limit keeps it on the branch of the seed (jogging must not
// flip the elbow because the solver wandered).
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/jacobian.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace tars::kin
{
namespace
{

using Twist = Eigen::Matrix<double, 6, 1>;

// [position error; rotation error as an axis-angle vector], base frame.
Twist pose_error(const Eigen::Isometry3d &target, const Eigen::Isometry3d &cur)
{
    Twist e;
    e.head<3>() = target.translation() - cur.translation();
    const Eigen::AngleAxisd aa(target.linear() * cur.linear().transpose());
    e.tail<3>() = aa.axis() * aa.angle();
    return e;
}

double error_norm(const Twist &e)
{
    return e.head<3>().norm() + e.tail<3>().norm();
}
// The damped step is a descent direction for the squared 2-norm, so steps are
// accepted on that, while convergence is judged on error_norm().
double merit(const Twist &e)
{
    return e.squaredNorm();
}

void project_limits(const RobotModel &m, JointVector &q)
{
    for (int i = 0; i < kJoints; ++i)
        q[i] = std::clamp(q[i], m.limits(i).min, m.limits(i).max);
}

} // namespace

NumericIkResult ik_numeric(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                           const JointVector &q_seed, const NumericIkOptions &opt)
{
    NumericIkResult r;
    r.q = q_seed;
    if (!T_base_tool.matrix().allFinite() || !q_seed.allFinite()) {
        r.q = q_seed.allFinite() ? q_seed : JointVector::Zero();
        r.position_error = r.rotation_error = INFINITY;
        return r;
    }
    if (opt.apply_limits)
        project_limits(m, r.q);
    Twist e = pose_error(T_base_tool, tool_pose(m, r.q));
    double err = error_norm(e);
    double f = merit(e);
    double lambda = 1e-3;
    for (r.iterations = 0; r.iterations < opt.max_iterations && err > opt.tolerance;
         ++r.iterations) {
        Jacobian J = jacobian_base(m, r.q);
        JointVector dq = JointVector::Zero();
        // Active set: a joint sitting on a limit whose step points outward is
        // frozen (its column removed) and the step recomputed, otherwise the
        // projection eats the step and the iteration stalls at the limit.
        for (int pass = 0; pass < 2; ++pass) {
            Jacobian A = J * J.transpose();
            A.diagonal().array() += lambda * lambda;
            dq = J.transpose() * A.ldlt().solve(e);
            if (!opt.apply_limits)
                break;
            bool frozen = false;
            for (int i = 0; i < kJoints; ++i) {
                const bool at_min = r.q[i] <= m.limits(i).min && dq[i] < 0;
                const bool at_max = r.q[i] >= m.limits(i).max && dq[i] > 0;
                if ((at_min || at_max) && !J.col(i).isZero()) {
                    J.col(i).setZero();
                    frozen = true;
                }
            }
            if (!frozen)
                break;
        }
        const double big = dq.cwiseAbs().maxCoeff();
        if (!std::isfinite(big))
            break;
        if (big > opt.max_step)
            dq *= opt.max_step / big;
        JointVector q_new = r.q + dq;
        if (opt.apply_limits)
            project_limits(m, q_new);
        const Twist e_new = pose_error(T_base_tool, tool_pose(m, q_new));
        const double f_new = merit(e_new);
        if (f_new < f) {
            r.q = q_new;
            e = e_new;
            f = f_new;
            err = error_norm(e);
            lambda = std::max(lambda * 0.3, 1e-9);
        } else {
            lambda *= 10;
            if (lambda > 1e8)
                break; // no descent direction left: a local minimum
        }
    }
    r.position_error = e.head<3>().norm();
    r.rotation_error = e.tail<3>().norm();
    r.converged = err <= opt.tolerance;
    return r;
}

std::optional<JointVector> solve_ik(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                                    const JointVector &q_current, IkStatus *status)
{
    auto set = [&](IkStatus s) {
        if (status)
            *status = s;
    };
    if (!T_base_tool.matrix().allFinite() || !q_current.allFinite()) {
        set(IkStatus::kInvalidInput);
        return std::nullopt;
    }
    if (m.ik_structure() == IkStructure::kPumaType) {
        const IkResult r = ik_analytic(m, T_base_tool, q_current);
        set(r.status);
        const int i = nearest_solution(r, q_current);
        if (i < 0)
            return std::nullopt;
        return r.solutions[static_cast<size_t>(i)].q;
    }
    const NumericIkResult r = ik_numeric(m, T_base_tool, q_current);
    // The numeric solver cannot tell "unreachable" from "stuck in a local
    // minimum"; both are reported as unreachable from this seed.
    set(r.converged ? IkStatus::kOk : IkStatus::kUnreachable);
    if (!r.converged)
        return std::nullopt;
    return r.q;
}

} // namespace tars::kin
