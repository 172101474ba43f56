// Calibration targets: a chessboard (COLSxROWS inner corners, OpenCV's
// count) or a ChArUco board, their 3-D corner coordinates, and finding them
// in an image.
//
// Board frame: origin at the first inner corner, x along the columns, y
// along the rows, z into the board (a right-handed frame whose z points away
// from a camera that sees the printed side). Metres.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace tars::calib
{

struct Board {
    enum class Kind { chessboard, charuco };
    Kind kind = Kind::chessboard;
    int cols = 0, rows = 0; // inner corners (ChArUco: squares - 1 each way)
    double square = 0;      // edge of one square, m
    double marker = 0;      // ChArUco: edge of the ArUco marker, m
    int dictionary = 0;     // ChArUco: cv::aruco::PREDEFINED_DICTIONARY_NAME

    std::string describe() const; // "chessboard 9x6, 25.0 mm" (for messages)
    int corner_count() const
    {
        return cols * rows;
    }
    // Corner id i (row-major: i = r * cols + c) at (c * square, r * square, 0).
    cv::Point3f corner(int id) const;
};

// "9x6" -> cols 9, rows 6 (each 2..64). False + *err naming the text.
bool parse_board_size(const std::string &text, int *cols, int *rows, std::string *err);

// Corners found in one image. ids are the board corner ids (0..n-1) of
// each point; a chessboard yields all of them in order, a ChArUco board
// those it could interpolate.
struct Detection {
    bool found = false;
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    std::string method; // "sb", "classic", "charuco"
};

// How hard detect_board looks for a chessboard. calibration: as thoroughly
// as OpenCV can (a failed search on a cluttered 640x480 image can take
// seconds). live: a bounded search of a small region several times a
// second (the live registration error): under 1 ms when the classic
// detector finds the board, ~25 ms at worst on this VM where calibration's
// takes 100-300 ms (docs/performance.md).
enum class DetectEffort { calibration, live };

// Chessboard, calibration: cv::findChessboardCornersSB (EXHAUSTIVE |
// ACCURACY), else the classic detector (adaptive threshold) refined with
// cornerSubPix. live: the classic detector on a plain threshold, else SB
// with no flags, either refined with cornerSubPix. ChArUco (either effort):
// markers, then interpolated corners (at least 6). gray is CV_8U.
Detection detect_board(const cv::Mat &gray, const Board &b,
                       DetectEffort effort = DetectEffort::calibration);

// Chessboards: the detectors may read the grid from either end (and
// mirrored). Puts the corners in one order: the board's x (along a row)
// turning clockwise onto its y in the image (the printed side seen), and,
// when cols + rows is odd (no half-turn symmetry), the square next to
// corner 0 (inside the grid) darker than the one next to the last corner
// (TargetFace draws the board's first square black). False when the colours cannot tell (symmetric
// boards, or too little contrast); the order is then only made right-handed.
bool canonical_corner_order(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *corners);

// Whether a board of this size can be seen at all in a w x h image (each
// square at least kMinSquarePx on the image's longer side). A board that
// fails this is a wrong --board, not a bad photo.
constexpr int kMinSquarePx = 4;
bool board_fits(const Board &b, int w, int h);

// Object and image points of the ids common to both detections (same order).
void common_points(const Board &b, const Detection &l, const Detection &r,
                   std::vector<cv::Point3f> *obj, std::vector<cv::Point2f> *pl,
                   std::vector<cv::Point2f> *pr);

} // namespace tars::calib
