// Geometric Jacobian and singularity measures, for the client's warnings
// ("wrist singular", "arm stretched") and for the numeric inverse.
#pragma once

#include "kin/robot_model.hpp"

namespace tars::kin
{

using Jacobian = Eigen::Matrix<double, 6, 6>;

// Rows 0-2: linear velocity of the tool point, rows 3-5: angular velocity,
// both in base-frame coordinates: [v; w] = J(q) dq.
Jacobian jacobian_base(const RobotModel &m, const JointVector &q);
// The same twist expressed in tool-frame coordinates.
Jacobian jacobian_tool(const RobotModel &m, const JointVector &q);

// Yoshikawa's measure sqrt(det(J J^T)) = |det J| for a 6x6 J (m^3/rad^3 mix:
// compare values of one arm only).
double manipulability(const Jacobian &J);

struct SingularityMeasures {
    // Smallest singular value of J with the linear rows divided by the arm's
    // reach (|a2| + |(a3, d4)|), so both halves are dimensionless; 0 at any
    // singularity, whatever the arm. Valid for every model.
    double sigma_min = 0;
    double manipulability = 0;
    // PUMA-type models only (analytic == true), each 0 at its singularity:
    bool analytic = false;
    double wrist = 0;    // |sin theta5|: axes 4 and 6 aligned
    double shoulder = 0; // m: wrist centre's distance from the singular surface
                         // (shoulder axis, or the offset cylinder r = |d2 + d3|)
    double elbow = 0;    // |sin psi|: forearm stretched out or folded back
};

SingularityMeasures singularity_measures(const RobotModel &m, const JointVector &q);

} // namespace tars::kin
