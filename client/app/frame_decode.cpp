#include "frame_decode.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace tars::client {

namespace {

bool fail(std::string *err, const char *eye, const std::string &what)
{
    if (err)
        *err = std::string(eye) + " image: " + what;
    return false;
}

} // namespace

bool decode_image(const tars::image_t &im, const char *eye, cv::Mat *bgr_out, std::string *err)
{
    if (im.size != static_cast<int32_t>(im.data.size()))
        return fail(err, eye, "size " + std::to_string(im.size) + " but " +
                                  std::to_string(im.data.size()) + " bytes of data");
    if (im.size == 0)
        return fail(err, eye, "empty (size 0)");
    if (im.format == tars::image_t::FORMAT_JPEG) {
        cv::Mat bgr = cv::imdecode(cv::Mat(1, im.size, CV_8U, const_cast<uint8_t *>(im.data.data())),
                                   cv::IMREAD_COLOR);
        if (bgr.empty())
            return fail(err, eye, "JPEG data does not decode");
        if (bgr.cols != im.width || bgr.rows != im.height)
            return fail(err, eye, "JPEG is " + std::to_string(bgr.cols) + "x" +
                                      std::to_string(bgr.rows) + " but width/height say " +
                                      std::to_string(im.width) + "x" + std::to_string(im.height));
        *bgr_out = bgr;
        return true;
    }
    int bpp;
    switch (im.format) {
    case tars::image_t::FORMAT_RGB24: bpp = 3; break;
    case tars::image_t::FORMAT_YUYV: bpp = 2; break;
    case tars::image_t::FORMAT_GREY: bpp = 1; break;
    default: return fail(err, eye, "unknown format " + std::to_string(im.format));
    }
    if (im.width <= 0 || im.height <= 0)
        return fail(err, eye, "width/height " + std::to_string(im.width) + "x" +
                                  std::to_string(im.height) + " is not an image size");
    if (im.format == tars::image_t::FORMAT_YUYV && im.width % 2)
        return fail(err, eye, "YUYV width " + std::to_string(im.width) + " is odd");
    if (im.stride < im.width * bpp)
        return fail(err, eye, "stride " + std::to_string(im.stride) + " is less than width*" +
                                  std::to_string(bpp));
    if (static_cast<int64_t>(im.stride) * im.height > im.size)
        return fail(err, eye, "stride*height " +
                                  std::to_string(static_cast<int64_t>(im.stride) * im.height) +
                                  " exceeds size " + std::to_string(im.size));
    auto *px = const_cast<uint8_t *>(im.data.data());
    switch (im.format) {
    case tars::image_t::FORMAT_RGB24:
        cv::cvtColor(cv::Mat(im.height, im.width, CV_8UC3, px, im.stride), *bgr_out,
                     cv::COLOR_RGB2BGR);
        break;
    case tars::image_t::FORMAT_YUYV:
        cv::cvtColor(cv::Mat(im.height, im.width, CV_8UC2, px, im.stride), *bgr_out,
                     cv::COLOR_YUV2BGR_YUYV);
        break;
    default:
        cv::cvtColor(cv::Mat(im.height, im.width, CV_8UC1, px, im.stride), *bgr_out,
                     cv::COLOR_GRAY2BGR);
        break;
    }
    return true;
}

} // namespace tars::client
