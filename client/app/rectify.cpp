// Undistorting the video for --rectify (see rectify.hpp for the choice of
// camera matrix).
#include "rectify.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace tars::client
{

cv::Mat plumb_bob_rectify_map(const tars::render::CameraModel &cam)
{
    // The plumb_bob model of OpenCV/ROS, with the skew in K both ways.
    const double fx = cam.K(0, 0), s = cam.K(0, 1), cx = cam.K(0, 2);
    const double fy = cam.K(1, 1), cy = cam.K(1, 2);
    const auto &d = cam.dist; // k1 k2 p1 p2 k3
    cv::Mat map(cam.height, cam.width, CV_32FC2);
    for (int v = 0; v < cam.height; v++) {
        cv::Vec2f *row = map.ptr<cv::Vec2f>(v);
        for (int u = 0; u < cam.width; u++) {
            const double y = (v - cy) / fy;
            const double x = (u - cx - s * y) / fx;
            const double r2 = x * x + y * y;
            const double k = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
            const double xd = x * k + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
            const double yd = y * k + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
            row[u] = cv::Vec2f(static_cast<float>(fx * xd + s * yd + cx),
                               static_cast<float>(fy * yd + cy));
        }
    }
    return map;
}

bool make_rectifier(const tars::render::CameraModel &cam, Rectifier *out, std::string *err)
{
    if (cam.width <= 0 || cam.height <= 0) {
        *err = cam.info_path + ": --rectify: no image size";
        return false;
    }
    Rectifier r;
    r.raw = cam;
    r.rectified = cam;
    r.rectified.dist = {0, 0, 0, 0, 0};
    cv::Mat K(3, 3, CV_64F), D(1, 5, CV_64F);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            K.at<double>(i, j) = cam.K(i, j);
    for (int i = 0; i < 5; i++)
        D.at<double>(0, i) = cam.dist[static_cast<size_t>(i)];
    const cv::Size size(cam.width, cam.height);
    cv::Mat fx_map;
    if (cam.K(0, 1) == 0.0) {
        cv::initUndistortRectifyMap(K, D, cv::Mat(), K, size, CV_32FC2, fx_map, cv::noArray());
    } else {
        fx_map = plumb_bob_rectify_map(cam);
    }
    // Fixed point: remap's fast path, and a third of the float map's size.
    cv::convertMaps(fx_map, cv::noArray(), r.map1, r.map2, CV_16SC2);
    *out = std::move(r);
    return true;
}

bool rectify_frame(const Rectifier &r, const cv::Mat &raw_bgr, cv::Mat *out, std::string *err)
{
    if (raw_bgr.type() != CV_8UC3 || raw_bgr.cols != r.raw.width || raw_bgr.rows != r.raw.height) {
        *err = "--rectify: frame is " + std::to_string(raw_bgr.cols) + "x" +
               std::to_string(raw_bgr.rows) + " (want " + std::to_string(r.raw.width) + "x" +
               std::to_string(r.raw.height) + " BGR for " + r.raw.info_path + ")";
        return false;
    }
    cv::remap(raw_bgr, *out, r.map1, r.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar::all(0));
    return true;
}

} // namespace tars::client
