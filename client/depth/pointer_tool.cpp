// The operator's pointer, tape measure and move-tool-there (pointer_tool.hpp).
#include "depth/pointer_tool.hpp"

#include "kin/forward.hpp"
#include "kin/ik.hpp"

#include <opencv2/imgproc.hpp>

namespace tars::depth
{

bool PointerTool::click(const StereoRectification &rect, const DepthFrame &depth,
                        const cv::Mat &left, const cv::Mat &right, int eye, cv::Point2d px,
                        std::string *why)
{
    PointResult p;
    if (!point_at(rect, depth, left, right, eye, px, &p, why))
        return false;
    if (points_.size() >= 2)
        points_.erase(points_.begin());
    points_.push_back(p);
    return true;
}

std::optional<double> PointerTool::tape() const
{
    if (points_.size() < 2)
        return std::nullopt;
    return distance(points_[0].p_base, points_[1].p_base);
}

std::optional<tars::kin::JointVector>
PointerTool::move_tool_there(const tars::kin::RobotModel &robot,
                             const tars::kin::JointVector &q_now, std::string *why) const
{
    if (points_.empty()) {
        *why = "no point chosen yet";
        return std::nullopt;
    }
    Eigen::Isometry3d T = tars::kin::tool_pose(robot, q_now);
    T.translation() = points_.back().p_base;
    tars::kin::IkStatus st;
    auto q = tars::kin::solve_ik(robot, T, q_now, &st);
    if (!q) {
        *why = std::string("the tool cannot reach the point with its current orientation (") +
               tars::kin::ik_status_name(st) + ")";
        return std::nullopt;
    }
    return q;
}

void draw_marker(cv::Mat &bgr, cv::Point2d px, const std::string &label)
{
    // Fixed point with 4 fractional bits: the marker sits on the sub-pixel spot.
    const int sh = 4;
    const cv::Point c(static_cast<int>(std::lround(px.x * 16)),
                      static_cast<int>(std::lround(px.y * 16)));
    const cv::Scalar ink(255, 255, 0), dark(0, 0, 0);
    for (int pass = 0; pass < 2; pass++) {
        const cv::Scalar &col = pass ? ink : dark;
        const int th = pass ? 1 : 3;
        cv::circle(bgr, c, 7 * 16, col, th, cv::LINE_AA, sh);
        cv::line(bgr, c - cv::Point(12 * 16, 0), c - cv::Point(3 * 16, 0), col, th, cv::LINE_AA,
                 sh);
        cv::line(bgr, c + cv::Point(3 * 16, 0), c + cv::Point(12 * 16, 0), col, th, cv::LINE_AA,
                 sh);
        cv::line(bgr, c - cv::Point(0, 12 * 16), c - cv::Point(0, 3 * 16), col, th, cv::LINE_AA,
                 sh);
        cv::line(bgr, c + cv::Point(0, 3 * 16), c + cv::Point(0, 12 * 16), col, th, cv::LINE_AA,
                 sh);
    }
    if (!label.empty()) {
        const cv::Point at(static_cast<int>(px.x) + 10, static_cast<int>(px.y) - 10);
        cv::putText(bgr, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, dark, 3, cv::LINE_AA);
        cv::putText(bgr, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
    }
}

} // namespace tars::depth
