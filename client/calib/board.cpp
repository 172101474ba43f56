#include "calib/board.hpp"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

namespace tars::calib
{

std::string Board::describe() const
{
    char buf[128];
    if (kind == Kind::charuco)
        std::snprintf(buf, sizeof buf, "ChArUco %dx%d corners, square %.1f mm, marker %.1f mm",
                      cols, rows, square * 1e3, marker * 1e3);
    else
        std::snprintf(buf, sizeof buf, "chessboard %dx%d, square %.1f mm", cols, rows,
                      square * 1e3);
    return buf;
}

cv::Point3f Board::corner(int id) const
{
    return cv::Point3f(float((id % cols) * square), float((id / cols) * square), 0.f);
}

bool parse_board_size(const std::string &text, int *cols, int *rows, std::string *err)
{
    int c = 0, r = 0;
    char x = 0, extra = 0;
    if (std::sscanf(text.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3 || (x != 'x' && x != 'X') ||
        c < 2 || r < 2 || c > 64 || r > 64) {
        if (err)
            *err = "'" + text + "': want COLSxROWS inner corners, each 2..64 (e.g. 9x6)";
        return false;
    }
    *cols = c;
    *rows = r;
    return true;
}

bool board_fits(const Board &b, int w, int h)
{
    // The board's squares (inner corners + 1 each way) at the smallest size
    // a detector resolves, in either orientation.
    int need_long = (std::max(b.cols, b.rows) + 1) * kMinSquarePx;
    int need_short = (std::min(b.cols, b.rows) + 1) * kMinSquarePx;
    return need_long <= std::max(w, h) && need_short <= std::min(w, h);
}

namespace
{

cv::Ptr<cv::aruco::CharucoBoard> make_charuco(const Board &b)
{
    auto dict = cv::aruco::getPredefinedDictionary(b.dictionary);
    return cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, float(b.square), float(b.marker),
                                           dict);
}

// cornerSubPix with a window inside one square: half the smallest distance
// between neighbouring corners, at most 11 px (OpenCV's sample uses 11 on
// 640x480 boards).
void refine_corners(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *pts)
{
    double min_d = 1e9;
    for (int r = 0; r < b.rows; ++r)
        for (int c = 0; c + 1 < b.cols; ++c)
            min_d = std::min(min_d,
                             double(cv::norm((*pts)[r * b.cols + c] - (*pts)[r * b.cols + c + 1])));
    int win = std::clamp(int(min_d / 2), 2, 11);
    cv::cornerSubPix(gray, *pts, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-4));
}

Detection detect_chessboard(const cv::Mat &gray, const Board &b, DetectEffort effort)
{
    Detection d;
    cv::Size pattern(b.cols, b.rows);
    std::vector<cv::Point2f> pts;
    if (effort == DetectEffort::live) {
        // Bounded: the classic detector on a plain threshold (under a
        // millisecond on the flange marker's region), else SB with no flags
        // (tens of ms); never the adaptive classic search, which takes
        // hundreds of ms on a region it finds nothing in.
        if (cv::findChessboardCorners(gray, pattern, pts, 0))
            d.method = "classic";
        else if (cv::findChessboardCornersSB(gray, pattern, pts, 0))
            d.method = "sb";
        else
            return d;
        refine_corners(gray, b, &pts);
    } else if (cv::findChessboardCornersSB(gray, pattern, pts,
                                           cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
        d.method = "sb";
    } else if (cv::findChessboardCorners(gray, pattern, pts,
                                         cv::CALIB_CB_ADAPTIVE_THRESH |
                                             cv::CALIB_CB_NORMALIZE_IMAGE)) {
        refine_corners(gray, b, &pts);
        d.method = "classic";
    } else {
        return d;
    }
    // One corner order for every image of a set, whichever detector found
    // it and from which end it read the grid.
    canonical_corner_order(gray, b, &pts);
    d.found = true;
    d.corners = pts;
    d.ids.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i)
        d.ids[i] = int(i);
    return d;
}

// interpolateCornersCharuco refines each corner with cornerSubPix at the
// aruco module's default accuracy (0.1 px, 30 iterations), starting from
// the marker homographies: on test_calib's renders that leaves the corners
// 0.70 px RMS from the truth with a 0.49 px mean offset, against 0.09 px for
// a chessboard (docs/calibration.md, "ChArUco corners"). Refined again here
// to 1e-3 px, with OpenCV's own window rule (the distance to the nearest
// marker corner less 2 px, 2..10 px, so the marker's edges stay out of the
// window): 0.12 px RMS, no offset.
void refine_charuco_corners(const cv::Mat &gray, const std::vector<std::vector<cv::Point2f>> &mk,
                            std::vector<cv::Point2f> *pts)
{
    const cv::TermCriteria tc(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-3);
    for (cv::Point2f &p : *pts) {
        double near = 1e9;
        for (const auto &m : mk)
            for (const cv::Point2f &c : m)
                near = std::min(near, double(cv::norm(c - p)));
        int win = std::clamp(int(near - 2), 2, 10);
        std::vector<cv::Point2f> one{p};
        cv::cornerSubPix(gray, one, cv::Size(win, win), cv::Size(-1, -1), tc);
        p = one[0];
    }
}

Detection detect_charuco(const cv::Mat &gray, const Board &b)
{
    Detection d;
    auto board = make_charuco(b);
    std::vector<std::vector<cv::Point2f>> mk;
    std::vector<int> mk_ids;
    auto params = cv::aruco::DetectorParameters::create();
    cv::aruco::detectMarkers(gray, board->dictionary, mk, mk_ids, params);
    if (mk_ids.size() < 2)
        return d;
    std::vector<cv::Point2f> pts;
    std::vector<int> ids;
    int n = cv::aruco::interpolateCornersCharuco(mk, mk_ids, gray, board, pts, ids);
    if (n < 6)
        return d;
    refine_charuco_corners(gray, mk, &pts);
    d.found = true;
    d.corners = pts;
    d.ids = ids;
    d.method = "charuco";
    return d;
}

} // namespace

namespace
{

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

bool canonical_corner_order(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *c)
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
    // The first square inside the grid at corner 0 and the one at the last
    // corner: inside, because the board's outer squares may be cut off or
    // run into the frame's edge. They have the colours of the outer corner
    // squares (same parity).
    double first = square_level(gray, H, 0.5, 0.5);
    double last = square_level(gray, H, b.cols - 1.5, b.rows - 1.5);
    if (first < 0 || last < 0 || std::abs(first - last) < 30)
        return false;
    if (first > last)
        std::reverse(c->begin(), c->end());
    return true;
}

Detection detect_board(const cv::Mat &gray, const Board &b, DetectEffort effort)
{
    try {
        return b.kind == Board::Kind::charuco ? detect_charuco(gray, b)
                                              : detect_chessboard(gray, b, effort);
    } catch (const cv::Exception &) {
        return Detection{}; // a detector that throws on an odd image found nothing
    }
}

void common_points(const Board &b, const Detection &l, const Detection &r,
                   std::vector<cv::Point3f> *obj, std::vector<cv::Point2f> *pl,
                   std::vector<cv::Point2f> *pr)
{
    std::map<int, cv::Point2f> right;
    for (size_t i = 0; i < r.ids.size(); ++i)
        right[r.ids[i]] = r.corners[i];
    obj->clear();
    pl->clear();
    pr->clear();
    for (size_t i = 0; i < l.ids.size(); ++i) {
        auto it = right.find(l.ids[i]);
        if (it == right.end())
            continue;
        obj->push_back(b.corner(l.ids[i]));
        pl->push_back(l.corners[i]);
        pr->push_back(it->second);
    }
}

} // namespace tars::calib
