// Depth from one stereo pair (stereo_depth.hpp).
#include "depth/stereo_depth.hpp"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <future>

namespace tars::depth
{

bool parse_matcher(const std::string &s, Matcher *m)
{
    if (s == "sgbm")
        *m = Matcher::kSGBM;
    else if (s == "bm")
        *m = Matcher::kBM;
    else
        return false;
    return true;
}

namespace
{

cv::Ptr<cv::StereoMatcher> make_matcher(const DepthOptions &opt)
{
    const int nd = std::max(16, (opt.num_disparities + 15) / 16 * 16);
    if (opt.matcher == Matcher::kBM) {
        // Measured on the filmed lab (docs/stereo.md): a 11 px window with
        // low texture (5) and uniqueness (5) thresholds; the flat-image
        // rule and the left-right check below do the pruning.
        auto bm = cv::StereoBM::create(nd, std::max(5, opt.bm_block | 1));
        bm->setTextureThreshold(5);
        bm->setUniquenessRatio(5);
        bm->setSpeckleWindowSize(50);
        bm->setSpeckleRange(2);
        return bm;
    }
    // P1/P2 as OpenCV's stereo_match sample; 3-way: the fastest mode,
    // within noise of the full 8-path one on the lab.
    const int bs = opt.block_size | 1;
    return cv::StereoSGBM::create(0, nd, bs, 8 * bs * bs, 32 * bs * bs, -1, 31, 10, 80, 2,
                                  cv::StereoSGBM::MODE_SGBM_3WAY);
}

} // namespace

StereoDepth::StereoDepth(const StereoRectification &rect, const DepthOptions &opt)
    : rect_(rect),
      opt_(opt), matcher_{make_matcher(opt), make_matcher(opt)}, lut_{depth_lookup(rect, 0),
                                                                      depth_lookup(rect, 1)}
{
}

void left_right_check(cv::Mat1f *left, cv::Mat1f *right, double max_diff)
{
    const cv::Mat1f L = left->clone(), R = right->clone();
    const int w = L.cols;
    for (int y = 0; y < L.rows; y++) {
        const float *l = L.ptr<float>(y), *r = R.ptr<float>(y);
        float *lo = left->ptr<float>(y), *ro = right->ptr<float>(y);
        for (int x = 0; x < w; x++) {
            if (l[x] > 0) {
                const int xr = static_cast<int>(std::lround(x - l[x]));
                if (xr < 0 || xr >= w || !(r[xr] > 0) || std::fabs(r[xr] - l[x]) > max_diff)
                    lo[x] = 0;
            }
            if (r[x] > 0) {
                const int xl = static_cast<int>(std::lround(x + r[x]));
                if (xl < 0 || xl >= w || !(l[xl] > 0) || std::fabs(l[xl] - r[x]) > max_diff)
                    ro[x] = 0;
            }
        }
    }
}

void drop_untextured(const cv::Mat1b &gray, int win, double min_sd, cv::Mat1f *disp)
{
    if (!(min_sd > 0) || win < 1)
        return;
    cv::Mat1f g, m, m2;
    gray.convertTo(g, CV_32F);
    cv::boxFilter(g, m, CV_32F, cv::Size(win, win));
    cv::boxFilter(g.mul(g), m2, CV_32F, cv::Size(win, win));
    const float t = static_cast<float>(min_sd * min_sd);
    for (int y = 0; y < g.rows; y++) {
        const float *a = m.ptr<float>(y), *b = m2.ptr<float>(y);
        float *d = disp->ptr<float>(y);
        for (int x = 0; x < g.cols; x++)
            if (b[x] - a[x] * a[x] < t)
                d[x] = 0;
    }
}

DepthLookup depth_lookup(const StereoRectification &rect, int eye)
{
    const cv::Size ws = rect.work;
    DepthLookup lut{cv::Mat1i(ws, -1), cv::Mat1f(ws, 0.0f)};
    const cv::Matx33d Rt = rect.R[eye].t();
    const double f = rect.f_work, cx = rect.cx_work[eye], cy = rect.cy_work;
    for (int j = 0; j < ws.height; j++) {
        const cv::Vec2f *m = rect.raw_to_rect[eye].ptr<cv::Vec2f>(j);
        for (int i = 0; i < ws.width; i++) {
            const int x = static_cast<int>(std::lround(m[i][0]));
            const int y = static_cast<int>(std::lround(m[i][1]));
            if (x < 0 || y < 0 || x >= ws.width || y >= ws.height)
                continue;
            lut.offset(j, i) = y * ws.width + x;
            lut.k(j, i) = static_cast<float>(
                f * rect.baseline *
                (Rt(2, 0) * (m[i][0] - cx) / f + Rt(2, 1) * (m[i][1] - cy) / f + Rt(2, 2)));
        }
    }
    return lut;
}

void depth_from_disparity(const DepthLookup &lut, const cv::Mat1f &disp, cv::Mat1f *z)
{
    z->create(lut.offset.size());
    CV_Assert(disp.isContinuous() && disp.size() == lut.offset.size());
    const float *d = disp.ptr<float>(0);
    for (int j = 0; j < z->rows; j++) {
        const int *o = lut.offset.ptr<int>(j);
        const float *k = lut.k.ptr<float>(j);
        float *zo = z->ptr<float>(j);
        for (int i = 0; i < z->cols; i++) {
            const float di = o[i] >= 0 ? d[o[i]] : 0.0f;
            zo[i] = di > 0 ? k[i] / di : 0.0f;
        }
    }
}

void depth_from_disparity(const StereoRectification &rect, int eye, const cv::Mat1f &disp,
                          cv::Mat1f *z)
{
    depth_from_disparity(depth_lookup(rect, eye), disp, z);
}

bool StereoDepth::compute(const cv::Mat &left, const cv::Mat &right, DepthFrame *out,
                          std::string *err)
{
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat *img[2] = {&left, &right};
    for (int e = 0; e < 2; e++) {
        if (img[e]->size() != rect_.full) {
            *err = std::string(e ? "right" : "left") + " image is " + std::to_string(img[e]->cols) +
                   "x" + std::to_string(img[e]->rows) + " but the stereo calibration (" +
                   rect_.cam[e].info_path + ") is " + std::to_string(rect_.full.width) + "x" +
                   std::to_string(rect_.full.height);
            return false;
        }
        if (img[e]->channels() == 3)
            cv::cvtColor(*img[e], gray_, cv::COLOR_BGR2GRAY);
        else
            gray_ = *img[e];
        cv::resize(gray_, small_, rect_.work, 0, 0, cv::INTER_AREA);
        cv::remap(small_, out->rect_gray[e], rect_.map1[e], rect_.map2[e], cv::INTER_LINEAR,
                  cv::BORDER_CONSTANT, 0);
    }
    // Left disparity as usual; the right one by matching the mirrored pair
    // (mirrored right as the reference), mirrored back. StereoBM runs on
    // one thread, so with it the eyes are matched at once (one matcher
    // each); StereoSGBM spreads itself over the cores already.
    auto match = [this, out](int e) {
        if (e == 0) {
            matcher_[0]->compute(out->rect_gray[0], out->rect_gray[1], disp16_[0]);
        } else {
            cv::flip(out->rect_gray[1], flip_[0], 1);
            cv::flip(out->rect_gray[0], flip_[1], 1);
            matcher_[1]->compute(flip_[0], flip_[1], disp16_[1]);
            cv::flip(disp16_[1], disp16_[1], 1);
        }
        disp16_[e].convertTo(out->disp[e], CV_32F, 1.0 / 16);
        // Invalid matches come out negative (minDisparity - 1).
        cv::threshold(out->disp[e], out->disp[e], 0.0, 0.0, cv::THRESH_TOZERO);
        drop_untextured(out->rect_gray[e], opt_.texture_win, opt_.texture_min, &out->disp[e]);
    };
    if (opt_.matcher == Matcher::kBM) {
        auto other = std::async(std::launch::async, match, 1);
        match(0);
        other.get();
    } else {
        match(0);
        match(1);
    }
    left_right_check(&out->disp[0], &out->disp[1], opt_.lr_max_diff);
    for (int e = 0; e < 2; e++)
        depth_from_disparity(lut_[e], out->disp[e], &out->z[e]);
    out->compute_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return true;
}

} // namespace tars::depth
