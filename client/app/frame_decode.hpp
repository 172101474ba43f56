// Turning a received tars::image_t into an RGB image, with every field of
// the message checked first: a sender bug or a damaged message must give an
// error naming the field, never a read past the buffer.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "tars/image_t.hpp"

namespace tars::client {

// Decodes raw RGB24 / YUYV / GREY or JPEG into *bgr (CV_8UC3 in OpenCV's
// B,G,R order, as the renderer's composite() and cv::imwrite take it).
// `eye` names the image in messages ("left", "right").
bool decode_image(const tars::image_t &im, const char *eye, cv::Mat *bgr, std::string *err);

} // namespace tars::client
