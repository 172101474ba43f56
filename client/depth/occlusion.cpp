// Occlusion of the phantom by real depth (occlusion.hpp).
#include "depth/occlusion.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace tars::depth
{

bool Occlusion::init(const tars::render::CameraModel &left, const tars::render::CameraModel &right,
                     cv::Size work, const OcclusionOptions &opt, std::string *err)
{
    opt_ = opt;
    const tars::render::CameraModel *c[2] = {&left, &right};
    for (int e = 0; e < 2; e++) {
        if (!make_pixel_rays(*c[e], work.width, work.height, &rays_[e], err))
            return false;
        full_[e] = cv::Size(c[e]->width, c[e]->height);
        state_[e] = cv::Mat1b::zeros(work);
        weight_[e] = cv::Mat1f::zeros(full_[e]);
    }
    return true;
}

void Occlusion::reset()
{
    for (auto &s : state_)
        s.setTo(0);
    for (auto &s : side_)
        s.release();
}

void Occlusion::refine_edges(int eye, const cv::Mat &video)
{
    cv::Mat1f &w = weight_[eye];
    if (video.size() != w.size() || video.type() != CV_8UC3 || opt_.edge_px <= 0)
        return;
    constexpr float kClear = 0.4f; // squared colour distances: a clear decision
    const cv::Mat1b prev = side_[eye].size() == w.size() ? side_[eye].clone() : cv::Mat1b();
    // Only around the phantom (where its front surface is, grown by the band).
    cv::Mat1b front_small = phantom_z_[eye] < INFINITY, front;
    const cv::Rect box = cv::boundingRect(front_small);
    if (box.empty())
        return;
    const double s = static_cast<double>(w.cols) / front_small.cols;
    const int R = opt_.edge_px;
    const cv::Rect roi =
        cv::Rect(static_cast<int>(box.x * s) - 2 * R, static_cast<int>(box.y * s) - 2 * R,
                 static_cast<int>(box.width * s) + 4 * R,
                 static_cast<int>(box.height * s) + 4 * R) &
        cv::Rect(0, 0, w.cols, w.rows);
    cv::Mat1f wr = w(roi);
    cv::Mat1b hidden = wr > 0.5f;
    if (cv::countNonZero(hidden) == 0)
        return;
    cv::resize(front_small, front, w.size(), 0, 0, cv::INTER_NEAREST);
    front = front(roi).clone();
    cv::Mat1b visible = front & ~hidden;
    // The sure parts of each side, and the band between them.
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * R + 1, 2 * R + 1});
    cv::Mat1b sure_h, sure_v, near_h, near_v;
    cv::erode(hidden, sure_h, k);
    cv::erode(visible, sure_v, k);
    cv::dilate(hidden, near_h, k);
    cv::dilate(visible, near_v, k);
    cv::Mat1b band = near_h & near_v & front;
    // Mean colour of each sure side within 2R of every pixel.
    // Smoothed a little: the sensor's noise must not flip a pixel's side
    // from one frame to the next.
    cv::Mat3f img;
    video(roi).convertTo(img, CV_32F);
    cv::blur(img, img, cv::Size(3, 3));
    const cv::Size win(4 * R + 1, 4 * R + 1);
    auto local_mean = [&](const cv::Mat1b &sure, cv::Mat3f *mean, cv::Mat1f *count) {
        cv::Mat1f m;
        sure.convertTo(m, CV_32F, 1.0 / 255);
        cv::Mat3f masked;
        cv::Mat planes[3] = {m, m, m}, m3;
        cv::merge(planes, 3, m3);
        cv::multiply(img, m3, masked);
        cv::boxFilter(masked, *mean, -1, win, cv::Point(-1, -1), false);
        cv::boxFilter(m, *count, -1, win, cv::Point(-1, -1), false);
    };
    cv::Mat3f mh, mv;
    cv::Mat1f nh, nv;
    local_mean(sure_h, &mh, &nh);
    local_mean(sure_v, &mv, &nv);
    for (int y = 0; y < roi.height; y++) {
        const uint8_t *b = band.ptr<uint8_t>(y);
        const cv::Vec3f *c = img.ptr<cv::Vec3f>(y), *ah = mh.ptr<cv::Vec3f>(y),
                        *av = mv.ptr<cv::Vec3f>(y);
        const float *ch = nh.ptr<float>(y), *cv_ = nv.ptr<float>(y);
        float *o = wr.ptr<float>(y);
        for (int x = 0; x < roi.width; x++) {
            // Both sides must be there to compare with (a few pixels each).
            if (!b[x] || ch[x] < 4 || cv_[x] < 4)
                continue;
            // A clear colour decision changes the side; a close one keeps
            // the side this pixel had in the last frame (hysteresis, as
            // for the stereo state: no flicker on a static scene).
            const cv::Vec3f dh = c[x] - ah[x] / ch[x], dv = c[x] - av[x] / cv_[x];
            const float eh = dh.dot(dh), ev = dv.dot(dv);
            if (eh < kClear * ev)
                o[x] = 1.0f;
            else if (ev < kClear * eh)
                o[x] = 0.0f;
            else if (!prev.empty())
                o[x] = prev(y + roi.y, x + roi.x) ? 1.0f : 0.0f;
        }
    }
    side_[eye].create(w.size());
    side_[eye].setTo(0);
    cv::Mat1b(wr > 0.5f).copyTo(side_[eye](roi));
    cv::GaussianBlur(wr, wr, cv::Size(3, 3), 0.8);
}

void Occlusion::update(int eye, const tars::render::CameraModel &cam,
                       const tars::SceneGeometry &phantom, const tars::SceneGeometry *actual,
                       const cv::Mat1f *stereo_z, const tars::SceneGeometry *arm_at_depth,
                       const cv::Mat *video)
{
    const PixelRays &rays = rays_[eye];
    ModelDepth &md = md_[eye];
    md.set(phantom, cam.T_camera_base);
    md.render(rays, &phantom_z_[eye]);
    // Everything below matters only where the phantom is: the other models
    // are cast there alone (the arm's grown by its min filter's reach).
    const cv::Rect front = cv::boundingRect(cv::Mat1b(phantom_z_[eye] < INFINITY));
    const int reach = opt_.robot_dilate_px;
    const cv::Rect near_front(front.x - reach, front.y - reach, front.width + 2 * reach,
                              front.height + 2 * reach);
    // The arm at the depth pair's time is often the actual arm itself (it
    // stood still): then one cast, over the larger rectangle, serves both.
    const bool arm_is_actual = stereo_z && actual && arm_at_depth == actual;
    if (actual) {
        md.set(*actual, cam.T_camera_base);
        md.render(rays, &actual_z_[eye], nullptr, arm_is_actual ? &near_front : &front);
        if (arm_is_actual)
            actual_z_[eye].copyTo(arm_z_[eye]);
        // Only where the phantom is the front model surface.
        cv::Mat1b behind = actual_z_[eye] <= phantom_z_[eye];
        phantom_z_[eye].setTo(INFINITY, behind);
    }
    cv::Mat1b &st = state_[eye];
    if (stereo_z) {
        const tars::SceneGeometry *arm = arm_at_depth ? arm_at_depth : actual ? actual : &phantom;
        if (!arm_is_actual) {
            md.set(*arm, cam.T_camera_base);
            md.render(rays, &arm_z_[eye], nullptr, &near_front);
        }
        // The nearest arm surface within robot_dilate_px: min filter.
        const int k = 2 * opt_.robot_dilate_px + 1;
        cv::erode(arm_z_[eye], arm_z_[eye], cv::getStructuringElement(cv::MORPH_RECT, {k, k}));
        for (int j = 0; j < rays.height; j++) {
            const float *pz = phantom_z_[eye].ptr<float>(j), *sz = stereo_z->ptr<float>(j),
                        *az = arm_z_[eye].ptr<float>(j);
            uint8_t *s = st.ptr<uint8_t>(j);
            for (int i = 0; i < rays.width; i++) {
                if (!std::isfinite(pz[i])) {
                    s[i] = 0;
                    continue;
                }
                const float z = sz[i];
                // No depth, or the robot itself: the state is kept.
                if (!(z > 0) || z > az[i] - opt_.robot_margin_m)
                    continue;
                const double gap = pz[i] - z;
                if (gap > opt_.on_m + opt_.on_rel * z)
                    s[i] = 1;
                else if (gap < opt_.off_m + opt_.off_rel * z)
                    s[i] = 0;
            }
        }
    } else {
        st.setTo(0, phantom_z_[eye] == INFINITY);
    }
    st.convertTo(weight_small_[eye], CV_32F);
    cv::GaussianBlur(weight_small_[eye], weight_small_[eye], cv::Size(3, 3), 0.8);
    cv::resize(weight_small_[eye], weight_[eye], full_[eye], 0, 0, cv::INTER_LINEAR);
    if (video)
        refine_edges(eye, *video);
}

void Occlusion::apply(int eye, tars::render::Overlay *ov) const
{
    const cv::Mat1f &w = weight_[eye];
    if (w.size() != ov->bgra.size())
        return;
    const cv::Rect roi = ov->roi & cv::Rect(0, 0, w.cols, w.rows);
    const float keep_hidden = static_cast<float>(opt_.faint);
    for (int v = roi.y; v < roi.y + roi.height; v++) {
        const float *wr = w.ptr<float>(v);
        const uint8_t *m = ov->mask.ptr<uint8_t>(v);
        uint8_t *p = ov->bgra.ptr<uint8_t>(v);
        for (int u = roi.x; u < roi.x + roi.width; u++) {
            if (wr[u] < 0.01f || m[u] < 1 || m[u] > tars::kMaskGripper)
                continue;
            // Premultiplied: scaling all four channels scales the alpha.
            const float k = 1.0f - wr[u] * (1.0f - keep_hidden);
            uint8_t *q = p + 4 * u;
            for (int c = 0; c < 4; c++)
                q[c] = static_cast<uint8_t>(q[c] * k + 0.5f);
        }
    }
}

} // namespace tars::depth
