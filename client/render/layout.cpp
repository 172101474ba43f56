// Stereo output layouts. Plain copies of rows and channels: no scaling and
// no filtering, so every output pixel is exactly one input pixel (or, for
// the anaglyph, channels of the two input pixels at the same position), which
// is what keeps the overlay's registration intact and the tests exact.
#include "render/layout.hpp"

#include <cstring>

namespace tars::render
{
namespace
{

std::string describe(const cv::Mat &m)
{
    return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " " + cv::typeToString(m.type());
}

// Both eyes must be non-empty CV_8UC3 of one size. `what` names the layout.
bool check_pair(const cv::Mat &left, const cv::Mat &right, const char *what, std::string *err)
{
    const cv::Mat *eyes[2] = {&left, &right};
    static const char *names[2] = {"left", "right"};
    for (int e = 0; e < 2; e++) {
        if (eyes[e]->empty()) {
            *err = std::string(what) + ": " + names[e] + " image is empty";
            return false;
        }
        if (eyes[e]->type() != CV_8UC3) {
            *err = std::string(what) + ": " + names[e] + " image is " + describe(*eyes[e]) +
                   ", want CV_8UC3 (BGR)";
            return false;
        }
    }
    if (left.size() != right.size()) {
        *err = std::string(what) + ": left image is " + describe(left) + " but right is " +
               describe(right);
        return false;
    }
    return true;
}

} // namespace

const char *layout_name(Layout layout)
{
    switch (layout) {
    case Layout::Separate:
        return "separate";
    case Layout::SideBySide:
        return "side-by-side";
    case Layout::AboveBelow:
        return "above-below";
    case Layout::Interlaced:
        return "interlaced";
    case Layout::Anaglyph:
        return "anaglyph";
    }
    return "unknown";
}

bool parse_layout(const std::string &name, Layout *out)
{
    for (Layout l : {Layout::Separate, Layout::SideBySide, Layout::AboveBelow, Layout::Interlaced,
                     Layout::Anaglyph}) {
        if (name == layout_name(l)) {
            *out = l;
            return true;
        }
    }
    return false;
}

cv::Size layout_size(Layout layout, cv::Size eye)
{
    switch (layout) {
    case Layout::SideBySide:
        return {2 * eye.width, eye.height};
    case Layout::AboveBelow:
        return {eye.width, 2 * eye.height};
    default:
        return eye;
    }
}

bool side_by_side(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err)
{
    if (!check_pair(left, right, "side-by-side", err))
        return false;
    cv::Mat m(left.rows, 2 * left.cols, CV_8UC3);
    left.copyTo(m(cv::Rect(0, 0, left.cols, left.rows)));
    right.copyTo(m(cv::Rect(left.cols, 0, right.cols, right.rows)));
    *out = m;
    return true;
}

bool above_below(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err)
{
    if (!check_pair(left, right, "above-below", err))
        return false;
    cv::Mat m(2 * left.rows, left.cols, CV_8UC3);
    left.copyTo(m(cv::Rect(0, 0, left.cols, left.rows)));
    right.copyTo(m(cv::Rect(0, left.rows, right.cols, right.rows)));
    *out = m;
    return true;
}

// Row r of the output is row r of its eye (not row r/2): each eye loses
// every other row but nothing moves, so a passive monitor's polarising
// filter on that row shows the eye exactly the pixels it would have had.
bool interlace_rows(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err)
{
    if (!check_pair(left, right, "interlaced", err))
        return false;
    cv::Mat m(left.rows, left.cols, CV_8UC3);
    const size_t row_bytes = static_cast<size_t>(left.cols) * 3;
    for (int r = 0; r < m.rows; r++)
        std::memcpy(m.ptr(r), (r % 2 ? right : left).ptr(r), row_bytes);
    *out = m;
    return true;
}

// Colour anaglyph for red(left)/cyan(right) glasses: B and G of the right
// eye, R of the left eye (OpenCV BGR order, so channels 0,1 from right and 2
// from left). Keeps the colours of the video as far as red-cyan can.
bool anaglyph_red_cyan(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err)
{
    if (!check_pair(left, right, "anaglyph", err))
        return false;
    cv::Mat m(left.rows, left.cols, CV_8UC3);
    const cv::Mat src[2] = {left, right};
    // Pairs (source channel, destination channel); sources numbered left's
    // 0..2 then right's 3..5.
    const int from_to[] = {3, 0, 4, 1, 2, 2};
    cv::mixChannels(src, 2, &m, 1, from_to, 3);
    *out = m;
    return true;
}

bool combine_stereo(const cv::Mat &left, const cv::Mat &right, Layout layout, cv::Mat *out,
                    std::string *err)
{
    switch (layout) {
    case Layout::SideBySide:
        return side_by_side(left, right, out, err);
    case Layout::AboveBelow:
        return above_below(left, right, out, err);
    case Layout::Interlaced:
        return interlace_rows(left, right, out, err);
    case Layout::Anaglyph:
        return anaglyph_red_cyan(left, right, out, err);
    case Layout::Separate:
        break;
    }
    *err = std::string("layout ") + layout_name(layout) +
           " has no combined image; write the two eyes as they are";
    return false;
}

} // namespace tars::render
