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
}

void Occlusion::update(int eye, const tars::render::CameraModel &cam,
                       const tars::SceneGeometry &phantom, const tars::SceneGeometry *actual,
                       const cv::Mat1f *stereo_z, const tars::SceneGeometry *arm_at_depth)
{
    const PixelRays &rays = rays_[eye];
    md_.set(phantom, cam.T_camera_base);
    md_.render(rays, &phantom_z_[eye]);
    if (actual) {
        md_.set(*actual, cam.T_camera_base);
        md_.render(rays, &actual_z_[eye]);
        // Only where the phantom is the front model surface.
        cv::Mat1b behind = actual_z_[eye] <= phantom_z_[eye];
        phantom_z_[eye].setTo(INFINITY, behind);
    }
    cv::Mat1b &st = state_[eye];
    if (stereo_z) {
        const tars::SceneGeometry *arm = arm_at_depth ? arm_at_depth : actual ? actual : &phantom;
        md_.set(*arm, cam.T_camera_base);
        md_.render(rays, &arm_z_[eye]);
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
