// Depth from one stereo pair: rectify at the reduced size, match (OpenCV
// StereoBM, or StereoSGBM), check left against right, and give the depth of
// every pixel of each eye's raw image grid (at the reduced size).
//
//   StereoDepth sd(rect, DepthOptions{});
//   DepthFrame f;
//   sd.compute(left_bgr, right_bgr, &f);     // f.z[0], f.z[1]: camera z, m; 0 = none
//
// Not thread-safe: one StereoDepth per thread (DepthWorker owns one).
#pragma once

#include "depth/rectification.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace tars::depth
{

enum class Matcher { kSGBM, kBM };

struct DepthOptions {
    double scale = 0.5; // disparity size / image size (0.5: 320x240 at VGA)
    // StereoBM measured better on the filmed lab (occlusion IoU, stability,
    // the floor's depth) at half SGBM's cost (docs/stereo.md).
    Matcher matcher = Matcher::kBM;
    int num_disparities = 64; // at the reduced size, multiple of 16
    int block_size = 5;       // SGBM's block, odd
    int bm_block = 11;        // StereoBM's window, odd
    double lr_max_diff = 1.0; // px (reduced size): left-right consistency
    // No depth where the rectified image is flat: the grey levels' standard
    // deviation in a texture_win x texture_win window (reduced size) under
    // this. There the matcher only copies its neighbours' disparity (a plain
    // wall beside the post takes the post's), which would hide the phantom
    // where nothing real is in front of it. 0: off.
    double texture_min = 2.0;
    int texture_win = 5;
};

// "sgbm" / "bm" -> Matcher; false for anything else.
bool parse_matcher(const std::string &s, Matcher *m);

struct DepthFrame {
    // Per eye, on the raw image's grid at the reduced size (rect.work):
    // camera-frame z in metres, 0 where no consistent match was found.
    cv::Mat1f z[2];
    // The rectified disparities (reduced size, px; <= 0 invalid), left
    // and right, after the left-right check.
    cv::Mat1f disp[2];
    cv::Mat1b rect_gray[2]; // the rectified reduced images that were matched
    cv::Mat img[2];   // the full-size images (DepthWorker keeps them: the pointer refines on them)
    int64_t t_us = 0; // capture time of the pair (left image)
    long index = -1;  // the caller's pair number
    double joints[6] = {0, 0, 0, 0, 0, 0}; // the arm at capture (robot-pixel removal)
    bool has_joints = false;
    double compute_ms = 0; // wall time of compute()
};

// For every pixel of eye e's raw work grid: where its disparity is read in
// the rectified image (row-major offset, -1 outside) and the constant k
// with camera z = k / d there. The rotation back into the camera frame
// and Z = f B / d in one factor: z = Z (r20 (u - cx) / f + r21 (v - cy) / f
// + r22), with (u, v) the pixel's own sub-pixel rectified position. Built
// once per rectification; applying it is one division per pixel.
struct DepthLookup {
    cv::Mat1i offset;
    cv::Mat1f k;
};
class StereoDepth
{
  public:
    StereoDepth(const StereoRectification &rect, const DepthOptions &opt);
    // Both images must have the calibrated size (rect.full), BGR or grey.
    // False + *err otherwise.
    bool compute(const cv::Mat &left, const cv::Mat &right, DepthFrame *out, std::string *err);
    const StereoRectification &rectification() const
    {
        return rect_;
    }
    const DepthOptions &options() const
    {
        return opt_;
    }

  private:
    StereoRectification rect_;
    DepthOptions opt_;
    cv::Ptr<cv::StereoMatcher> matcher_[2]; // one per eye: they may run at once
    DepthLookup lut_[2];
    cv::Mat gray_, small_, disp16_[2], flip_[2];
};

DepthLookup depth_lookup(const StereoRectification &rect, int eye);
void depth_from_disparity(const DepthLookup &lut, const cv::Mat1f &disp, cv::Mat1f *z);

// The same in one call (exposed for tests with synthetic disparities).
void depth_from_disparity(const StereoRectification &rect, int eye, const cv::Mat1f &disp,
                          cv::Mat1f *z);

// Sets disp to 0 where the grey image's local standard deviation (win x
// win) is under min_sd.
void drop_untextured(const cv::Mat1b &gray, int win, double min_sd, cv::Mat1f *disp);

// Keeps disp[0](x) only where disp[1](x - disp[0](x)) agrees within
// max_diff, and the same the other way; the rest becomes 0.
void left_right_check(cv::Mat1f *left, cv::Mat1f *right, double max_diff);

} // namespace tars::depth
