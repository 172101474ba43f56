#include "frame_decode.hpp"

#include <opencv2/imgproc.hpp>
#include <turbojpeg.h>

#include <memory>

namespace tars::client
{

namespace
{

struct TjFree {
    void operator()(void *h) const
    {
        tjDestroy(static_cast<tjhandle>(h));
    }
};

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
        return fail(err, eye,
                    "size " + std::to_string(im.size) + " but " + std::to_string(im.data.size()) +
                        " bytes of data");
    if (im.size == 0)
        return fail(err, eye, "empty (size 0)");
    if (im.width <= 0 || im.height <= 0 || im.width > kMaxImageSide || im.height > kMaxImageSide)
        return fail(err, eye,
                    "width/height " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                        " is not an image size (1.." + std::to_string(kMaxImageSide) + ")");
    if (im.format == tars::image_t::FORMAT_JPEG) {
        // The header first: a 1 KB JPEG may claim 30000x30000. Nothing is
        // allocated for pixels until its size equals the declared one.
        thread_local std::unique_ptr<void, TjFree> tj(tjInitDecompress());
        if (!tj)
            return fail(err, eye, "cannot initialise the JPEG decoder");
        auto *jpeg = const_cast<unsigned char *>(im.data.data());
        int w = 0, h = 0, subsamp = 0, colorspace = 0;
        if (tjDecompressHeader3(tj.get(), jpeg, static_cast<unsigned long>(im.size), &w, &h,
                                &subsamp, &colorspace) != 0)
            return fail(err, eye,
                        std::string("JPEG header does not decode: ") + tjGetErrorStr2(tj.get()));
        if (w != im.width || h != im.height)
            return fail(err, eye,
                        "JPEG is " + std::to_string(w) + "x" + std::to_string(h) +
                            " but width/height say " + std::to_string(im.width) + "x" +
                            std::to_string(im.height));
        cv::Mat bgr(h, w, CV_8UC3);
        if (tjDecompress2(tj.get(), jpeg, static_cast<unsigned long>(im.size), bgr.data, w,
                          static_cast<int>(bgr.step), h, TJPF_BGR, 0) != 0)
            return fail(err, eye,
                        std::string("JPEG data does not decode: ") + tjGetErrorStr2(tj.get()));
        *bgr_out = bgr;
        return true;
    }
    int bpp;
    switch (im.format) {
    case tars::image_t::FORMAT_RGB24:
        bpp = 3;
        break;
    case tars::image_t::FORMAT_YUYV:
        bpp = 2;
        break;
    case tars::image_t::FORMAT_GREY:
        bpp = 1;
        break;
    default:
        return fail(err, eye, "unknown format " + std::to_string(im.format));
    }
    if (im.format == tars::image_t::FORMAT_YUYV && im.width % 2)
        return fail(err, eye, "YUYV width " + std::to_string(im.width) + " is odd");
    if (im.stride < im.width * bpp)
        return fail(err, eye,
                    "stride " + std::to_string(im.stride) + " is less than width*" +
                        std::to_string(bpp));
    if (static_cast<int64_t>(im.stride) * im.height > im.size)
        return fail(err, eye,
                    "stride*height " + std::to_string(static_cast<int64_t>(im.stride) * im.height) +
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

CalibFit fit_calibration(const tars::render::CameraModel &cal, cv::Size image,
                         tars::render::CameraModel *scaled, std::string *why)
{
    if (image.width == cal.width && image.height == cal.height) {
        *scaled = cal;
        return CalibFit::Same;
    }
    std::string sizes = std::to_string(image.width) + "x" + std::to_string(image.height) +
                        " but the calibration " + cal.info_path + " is " +
                        std::to_string(cal.width) + "x" + std::to_string(cal.height);
    if (image.width <= 0 || image.height <= 0 || cal.width <= 0 || cal.height <= 0 ||
        int64_t(image.width) * cal.height != int64_t(image.height) * cal.width) {
        if (why)
            *why = "image is " + sizes + " (another aspect ratio: not scaled)";
        return CalibFit::Mismatch;
    }
    // As ROS image_proc's resize does: focal lengths and principal point
    // scale with the image; distortion is in normalised coordinates and
    // stays. P scales the same way (its 4th column is fx*B, also scaled).
    const double sx = double(image.width) / cal.width, sy = double(image.height) / cal.height;
    *scaled = cal;
    scaled->width = image.width;
    scaled->height = image.height;
    scaled->K.row(0) *= sx;
    scaled->K.row(1) *= sy;
    scaled->P.row(0) *= sx;
    scaled->P.row(1) *= sy;
    if (why)
        *why = "image is " + sizes + ": same aspect ratio, calibration scaled by " +
               std::to_string(sx);
    return CalibFit::Scaled;
}

} // namespace tars::client
