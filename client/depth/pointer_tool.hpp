// What the operator does with the 3D pointer, as plain state (no window, no
// LCM): click points in either eye, keep the last two as a tape measure,
// and move the phantom's tool to a chosen point by IK with its current
// orientation. The window and tars-client --headless --point drive it.
//
//   PointerTool t;
//   t.click(rect, depth, left, right, eye, {u, v}, &why);   // adds a point
//   if (t.tape()) printf("%.3f m", *t.tape());
//   auto q = t.move_tool_there(robot, q_phantom, &why);      // new phantom joints
#pragma once

#include "depth/pointer.hpp"
#include "kin/robot_model.hpp"

#include <optional>
#include <string>
#include <vector>

namespace tars::depth
{

class PointerTool
{
  public:
    // Points the pixel; on success the point becomes the newest (at most
    // two are kept: the tape measure's ends). False + *why otherwise (the
    // points are unchanged).
    bool click(const StereoRectification &rect, const DepthFrame &depth, const cv::Mat &left,
               const cv::Mat &right, int eye, cv::Point2d px, std::string *why);
    void clear()
    {
        points_.clear();
    }
    const std::vector<PointResult> &points() const
    {
        return points_;
    }
    // The distance between the two points (m), when there are two.
    std::optional<double> tape() const;
    // Joints that put the tool point (kin::tool_pose) at the newest point
    // with the orientation it has at q_now: the closed-form branch nearest
    // q_now. nullopt + *why (no point yet, unreachable, outside the limits).
    std::optional<tars::kin::JointVector> move_tool_there(const tars::kin::RobotModel &robot,
                                                          const tars::kin::JointVector &q_now,
                                                          std::string *why) const;

  private:
    std::vector<PointResult> points_;
};

// A marker for a pointed spot drawn into a BGR image: a ring with a cross,
// and the label beside it. The same spot in both eyes shows a good match.
void draw_marker(cv::Mat &bgr, cv::Point2d px, const std::string &label);

} // namespace tars::depth
