// Lens distortion for the overlay. The renderer draws an ideal pinhole image
// (same fx, fy, skew) that is larger than the camera image by a margin wide
// enough to hold everything the distorted field of view sees; this map then
// says, for every pixel of the distorted camera image, where it lies in that
// pinhole render. Computed once per camera intrinsics, applied per frame
// with cv::remap.
#pragma once

#include "render/camera_model.hpp"

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace tars::render
{

struct DistortionMap {
    int out_width = 0, out_height = 0; // the camera image
    int pinhole_width = 0, pinhole_height = 0;
    // K of the pinhole render: the camera's K with cx, cy shifted by the margin.
    Eigen::Matrix3d K_pinhole = Eigen::Matrix3d::Identity();
    bool identity = true; // no distortion: pinhole render == output image
    // For cv::remap of the pinhole render into the camera image:
    cv::Mat linear1, linear2; // CV_16SC2 + CV_16UC1, bilinear (colour)
    cv::Mat nearest;          // CV_16SC2, the nearer bilinear tap (label mask)
    int invalid_pixels = 0;   // output pixels where undistortion did not converge
    // The output image in kTile x kTile tiles; for each (row-major) the box
    // of pinhole pixels its map reads (bilinear taps included), or an empty
    // rect. Lets a frame clear/draw/decode/warp only where geometry is.
    static constexpr int kTile = 16;
    int tiles_x = 0, tiles_y = 0;
    std::vector<cv::Rect> tile_src;
};

// Largest pinhole render accepted, per side, as a multiple of the image size;
// a calibration needing more is rejected as unusable for overlays.
constexpr double kMaxPinholeScale = 3.0;

bool build_distortion_map(const CameraModel &cam, DistortionMap *out, std::string *err);

// Distorted normalized image coordinates (K^-1 already applied by the caller,
// skew included: cv::undistortPoints ignores K[0][1]) -> ideal ones through
// cam's distortion, by cv::undistortPoints iterated up to max_iterations to
// 1e-12 (its default 5 leave ~1 px in the corners for k1 ~ -0.3). false with
// *err naming cam's calibration file when OpenCV refuses the coefficients.
// The one undistortion of the overlay, the stereo rays and the filmed lab.
bool undistort_normalized(const CameraModel &cam, const std::vector<cv::Point2d> &distorted,
                          int max_iterations, std::vector<cv::Point2d> *ideal, std::string *err);

// The per-frame warp, fused with the decode of the renderer's packed GL
// record (renderer.cpp: R = id, G = intensity, B = item, A = covered):
// for each output pixel of `roi` (inside the camera image) it reads the
// record at the map's pinhole position and writes premultiplied BGRA
// (bilinear, through luts[item * 256 + intensity]) into *bgra and the label
// (nearest) into *mask. Both must be ZERO in `roi` on entry: only pixels
// that see a covered record pixel are written (the renderer keeps its
// overlays zero outside their ROI, so this costs nothing there). `rec` holds the pinhole box `src`,
// stride_px pixels per row; pixels outside `src` read as transparent, so `src` must hold every tap
// of `roi` (DistortionMap::tile_src). Same result as decoding the whole box and calling cv::remap
// (INTER_LINEAR / INTER_NEAREST, constant 0 border) with linear1/linear2 and nearest, to the bit (a
// test checks it), but one pass, one thread, no intermediate image, and the uncovered pixels (most
// of them) cost a four-byte test. Needs a map with identity == false.
void warp_record(const DistortionMap &m, const uint8_t *rec, int stride_px, const cv::Rect &src,
                 const uint32_t *luts, const cv::Rect &roi, cv::Mat *bgra, cv::Mat *mask);

// Applies plumb_bob distortion to normalized coordinates (x, y) -> (xd, yd).
// Exposed for the map's round-trip check (and tests).
void distort_normalized(const std::array<double, 5> &d, double x, double y, double *xd, double *yd);

} // namespace tars::render
