#include "calib/flange_marker.hpp"

#include "calib/target_render.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace tars::calib
{

FlangeMarker default_flange_marker()
{
    FlangeMarker m;
    m.board.kind = Board::Kind::chessboard;
    m.board.cols = 5;
    m.board.rows = 4;
    m.board.square = 0.030;
    // The printed side faces out along the flange's z, so the board's z
    // (away from the printed side) is -z_flange: a half turn about x. The
    // corner grid is centred on the flange axis, 10 cm out (the gripper's
    // palm and fingers reach 9 cm).
    m.T_flange_marker.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    m.T_flange_marker.translation() =
        Eigen::Vector3d(-0.5 * (m.board.cols - 1) * m.board.square,
                        0.5 * (m.board.rows - 1) * m.board.square, 0.10);
    return m;
}

Box marker_plate_box(const FlangeMarker &m, const Eigen::Isometry3d &T_base_flange, uint8_t id)
{
    TargetFace face(m.board, m.margin_squares);
    cv::Rect2d p = face.plate();
    // Printed face at board z = 0, the plate behind it (board +z).
    Eigen::Isometry3d T_marker_box = Eigen::Isometry3d::Identity();
    T_marker_box.translation() =
        Eigen::Vector3d(p.x + p.width / 2, p.y + p.height / 2, m.thickness / 2);
    return Box{T_base_flange * m.T_flange_marker * T_marker_box,
               Eigen::Vector3d(p.width, p.height, m.thickness), id};
}

std::vector<Eigen::Vector3d> marker_corners_in_flange(const FlangeMarker &m)
{
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < m.board.corner_count(); ++i) {
        cv::Point3f p = m.board.corner(i);
        out.push_back(m.T_flange_marker * Eigen::Vector3d(p.x, p.y, p.z));
    }
    return out;
}

bool order_marker_corners(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *c)
{
    return canonical_corner_order(gray, b, c);
}

bool detect_flange_marker(const cv::Mat &gray, const FlangeMarker &m,
                          std::vector<cv::Point2f> *corners, DetectEffort effort)
{
    Detection d = detect_board(gray, m.board, effort);
    if (!d.found || int(d.corners.size()) != m.board.corner_count())
        return false;
    *corners = d.corners;
    return order_marker_corners(gray, m.board, corners);
}

} // namespace tars::calib
