#include "calib/flange_marker.hpp"

#include "calib/target_render.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace tars::calib {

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

namespace {

// Mean grey level inside the square centred at board coordinates (gx, gy)
// in units of squares, through the homography of the detected grid.
double square_level(const cv::Mat &gray, const cv::Mat &H, double gx, double gy)
{
    std::vector<cv::Point2f> src, dst;
    for (double dy = -0.25; dy <= 0.25; dy += 0.125)
        for (double dx = -0.25; dx <= 0.25; dx += 0.125)
            src.emplace_back(float(gx + dx), float(gy + dy));
    cv::perspectiveTransform(src, dst, H);
    double s = 0;
    int n = 0;
    for (const cv::Point2f &p : dst) {
        int u = int(std::lround(p.x)), v = int(std::lround(p.y));
        if (u < 0 || v < 0 || u >= gray.cols || v >= gray.rows)
            continue;
        s += gray.at<uint8_t>(v, u);
        ++n;
    }
    return n ? s / n : -1;
}

} // namespace

bool order_marker_corners(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *c)
{
    if (int(c->size()) != b.corner_count())
        return false;
    // Seen from its printed side, the board's x (along a row) turns
    // clockwise onto its y (down the rows) in the image, as the camera's own
    // x and y do. A mirrored read-out (rows reversed) is put right first.
    cv::Point2f ex = (*c)[b.cols - 1] - (*c)[0], ey = (*c)[(b.rows - 1) * b.cols] - (*c)[0];
    if (ex.x * ey.y - ex.y * ey.x < 0) {
        std::vector<cv::Point2f> m(c->size());
        for (int r = 0; r < b.rows; ++r)
            for (int k = 0; k < b.cols; ++k)
                m[r * b.cols + k] = (*c)[(b.rows - 1 - r) * b.cols + k];
        *c = m;
    }
    std::vector<cv::Point2f> grid;
    for (int i = 0; i < b.corner_count(); ++i)
        grid.emplace_back(float(i % b.cols), float(i / b.cols));
    cv::Mat H = cv::findHomography(grid, *c);
    if (H.empty())
        return false;
    // The square outside corner 0 and the one outside the last corner.
    double first = square_level(gray, H, -0.5, -0.5);
    double last = square_level(gray, H, b.cols - 0.5, b.rows - 0.5);
    if (first < 0 || last < 0 || std::abs(first - last) < 30)
        return false;
    if (first > last)
        std::reverse(c->begin(), c->end());
    return true;
}

bool detect_flange_marker(const cv::Mat &gray, const FlangeMarker &m,
                          std::vector<cv::Point2f> *corners)
{
    Detection d = detect_board(gray, m.board);
    if (!d.found || int(d.corners.size()) != m.board.corner_count())
        return false;
    *corners = d.corners;
    return order_marker_corners(gray, m.board, corners);
}

} // namespace tars::calib
