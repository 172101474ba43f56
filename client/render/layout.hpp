// Output layouts of a composited stereo pair: how the two eyes' images are
// packed for a particular kind of stereo display (docs/rendering.md,
// "Layouts and HUD").
//
//   cv::Mat out;
//   if (!tars::render::combine_stereo(left, right, Layout::SideBySide, &out, &err)) ...
//
// Every function takes two CV_8UC3 BGR images of the same size, never
// changes them, writes a new image to *out and returns true; on a size or
// type mismatch (or an empty image) it returns false with a one-line reason
// in *err and leaves *out untouched. Nothing is scaled: side-by-side and
// above/below keep each eye at full resolution, so a pixel of one eye keeps
// its coordinates inside its half and overlay registration is preserved.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace tars::render
{

enum class Layout {
    Separate,   // two files, L and R unchanged (no combined image)
    SideBySide, // L | R, 2W x H
    AboveBelow, // L over R, W x 2H (the thesis's sync-doubling, §3.13)
    Interlaced, // W x H: even rows (0, 2, ...) from L, odd rows from R
    Anaglyph,   // W x H red-cyan: red from L, green and blue from R
};

// "separate", "side-by-side", "above-below", "interlaced", "anaglyph".
const char *layout_name(Layout layout);
// False for any other name (*out untouched).
bool parse_layout(const std::string &name, Layout *out);
// The combined image's size for eyes of size `eye` (Separate: `eye`).
cv::Size layout_size(Layout layout, cv::Size eye);

bool side_by_side(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err);
bool above_below(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err);
bool interlace_rows(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err);
bool anaglyph_red_cyan(const cv::Mat &left, const cv::Mat &right, cv::Mat *out, std::string *err);

// Dispatches to one of the above. Separate has no single combined image:
// it returns false with a reason (the caller writes the two eyes itself).
bool combine_stereo(const cv::Mat &left, const cv::Mat &right, Layout layout, cv::Mat *out,
                    std::string *err);

} // namespace tars::render
