// Turning a received tars::image_t into an RGB image, with every field of
// the message checked first: a sender bug or a damaged message must give an
// error naming the field, never a read past the buffer.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "render/camera_model.hpp"
#include "tars/image_t.hpp"

namespace tars::client
{

// No side of a received image may exceed this (pixels): with the datagram
// bounding the bytes, it bounds what one frame can make the client allocate.
constexpr int kMaxImageSide = 8192;

// Decodes raw RGB24 / YUYV / GREY or JPEG into *bgr (CV_8UC3 in OpenCV's
// B,G,R order, as the renderer's composite() and cv::imwrite take it).
// A JPEG's header is read first (tjDecompressHeader3) and must give the
// declared width and height before any pixel memory is allocated.
// `eye` names the image in messages ("left", "right").
bool decode_image(const tars::image_t &im, const char *eye, cv::Mat *bgr, std::string *err);

// How a received image fits the camera's calibration: Same size; Scaled,
// another resolution with the same aspect ratio (*scaled is the calibration
// scaled to it, as image_proc does); Mismatch (the frame cannot be drawn
// on: skip it). *why says which, for a message.
enum class CalibFit { Same, Scaled, Mismatch };
CalibFit fit_calibration(const tars::render::CameraModel &cal, cv::Size image,
                         tars::render::CameraModel *scaled, std::string *why);

} // namespace tars::client
