// Input checks, detection and pairing, then the per-camera and stereo
// solves (stereo_calib.hpp). Every input problem is found before anything
// is solved, so a bad set fails fast and names its files.
#include "calib/stereo_calib.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <thread>

namespace tars::calib
{

std::vector<std::string> glob_sorted(const std::string &pattern)
{
    std::vector<std::string> out;
    glob_t g{};
    if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
        for (size_t i = 0; i < g.gl_pathc; ++i)
            out.push_back(g.gl_pathv[i]);
    globfree(&g);
    std::sort(out.begin(), out.end());
    return out;
}

namespace
{

std::string base_name(const std::string &p)
{
    size_t s = p.find_last_of('/');
    return s == std::string::npos ? p : p.substr(s + 1);
}

std::string list_names(const std::vector<std::string> &names, size_t max = 8)
{
    std::string s;
    for (size_t i = 0; i < names.size() && i < max; ++i)
        s += (i ? ", " : "") + names[i];
    if (names.size() > max)
        s += ", ... (" + std::to_string(names.size()) + " in all)";
    return s;
}

double median(std::vector<double> v)
{
    if (v.empty())
        return 0;
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

__attribute__((format(printf, 1, 2))) std::string fmt(const char *f, ...)
{
    char buf[1024];
    va_list ap;
    va_start(ap, f);
    std::vsnprintf(buf, sizeof buf, f, ap);
    va_end(ap);
    return buf;
}

// Loads both lists, checks sizes and readability; fills out->left/right.
int load_images(const StereoOptions &o, StereoResult *out, std::vector<cv::Mat> imgs[2],
                std::string *err, const Progress &progress)
{
    std::vector<std::string> files[2] = {glob_sorted(o.left_glob), glob_sorted(o.right_glob)};
    const char *side[2] = {"left", "right"};
    const std::string *pat[2] = {&o.left_glob, &o.right_glob};
    for (int s = 0; s < 2; ++s)
        if (files[s].empty()) {
            *err = fmt("--%s '%s': matches no file", side[s], pat[s]->c_str());
            return 1;
        }
    if (files[0].size() != files[1].size()) {
        *err = fmt("--left matches %zu files but --right %zu: images are paired by sorted name, "
                   "so the counts must be equal",
                   files[0].size(), files[1].size());
        return 1;
    }
    for (int s = 0; s < 2; ++s) {
        for (const std::string &f : files[s]) {
            cv::Mat g = cv::imread(f, cv::IMREAD_GRAYSCALE);
            if (g.empty()) {
                *err = f + ": cannot read as an image (missing, unreadable or not an image file)";
                return 1;
            }
            if (out->size.width == 0)
                out->size = g.size();
            if (g.size() != out->size) {
                *err = fmt("%s is %dx%d but %s is %dx%d: all images must have one size", f.c_str(),
                           g.cols, g.rows, files[0][0].c_str(), out->size.width, out->size.height);
                return 1;
            }
            imgs[s].push_back(g);
            ImageView v;
            v.path = f;
            v.name = base_name(f);
            (s ? out->right : out->left).push_back(v);
        }
    }
    progress(fmt("%zu pairs of %dx%d images", files[0].size(), out->size.width, out->size.height));
    return 0;
}

// detect_board on every image of both eyes, on one thread per core;
// take() waits for one result. The destructor joins the threads.
class ImageSearch
{
  public:
    ImageSearch(std::vector<cv::Mat> imgs[2], size_t pairs, const Board &b)
        : imgs_(imgs), board_(b), det_(2 * pairs), done_(2 * pairs, 0)
    {
        const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
        for (size_t t = 0; t < std::min<size_t>(cores, det_.size()); ++t)
            pool_.emplace_back([this] { work(); });
    }
    ~ImageSearch()
    {
        next_ = det_.size(); // left early (an exception): no new image is started
        for (std::thread &t : pool_)
            t.join();
    }
    ImageSearch(const ImageSearch &) = delete;
    ImageSearch &operator=(const ImageSearch &) = delete;

    Detection take(size_t pair, int eye)
    {
        const size_t k = 2 * pair + size_t(eye);
        std::unique_lock<std::mutex> l(mu_);
        cv_.wait(l, [&] { return done_[k] != 0; });
        return std::move(det_[k]);
    }

  private:
    void work()
    {
        for (size_t k; (k = next_++) < det_.size();) {
            Detection d = detect_board(imgs_[k % 2][k / 2], board_);
            std::lock_guard<std::mutex> l(mu_);
            det_[k] = std::move(d);
            done_[k] = 1;
            cv_.notify_all();
        }
    }

    std::vector<cv::Mat> *imgs_;
    const Board &board_;
    std::vector<Detection> det_;
    std::vector<char> done_;
    std::atomic<size_t> next_{0};
    std::mutex mu_;
    std::condition_variable cv_;
    std::vector<std::thread> pool_;
};

int detect_all(const StereoOptions &o, StereoResult *out, std::vector<cv::Mat> imgs[2],
               std::string *err, const Progress &progress)
{
    if (!board_fits(o.board, out->size.width, out->size.height)) {
        *err = fmt("--board %dx%d cannot fit in %dx%d images (it needs at least %d px per "
                   "square): is COLSxROWS the count of inner corners?",
                   o.board.cols, o.board.rows, out->size.width, out->size.height, kMinSquarePx);
        return 2;
    }
    const size_t n = out->left.size();
    // The search is nearly all of the time this command takes (~0.8 s per
    // 640x480 image on the 2-core VM, one thread inside OpenCV): the images
    // are searched on one thread per core, and the pairs reported in order
    // as they complete.
    ImageSearch search(imgs, n, o.board);
    std::vector<std::string> missing_pairs;
    int found_any = 0;
    for (size_t i = 0; i < n; ++i) {
        for (int s = 0; s < 2; ++s) {
            ImageView &v = s ? out->right[i] : out->left[i];
            v.det = search.take(i, s);
            found_any += v.det.found;
        }
        const Detection &l = out->left[i].det, &r = out->right[i].det;
        bool both = l.found && r.found;
        progress(fmt("[%2zu/%zu] %-20s %-9s %-20s %-9s%s", i + 1, n, out->left[i].name.c_str(),
                     l.found ? l.method.c_str() : "no board", out->right[i].name.c_str(),
                     r.found ? r.method.c_str() : "no board", both ? "" : "  (pair not used)"));
        if (both) {
            std::vector<cv::Point3f> obj;
            std::vector<cv::Point2f> pl, pr;
            common_points(o.board, l, r, &obj, &pl, &pr);
            if (obj.size() >= 6) {
                out->pairs.push_back(int(i));
                continue;
            }
        }
        missing_pairs.push_back(out->left[i].name + "/" + out->right[i].name);
    }
    if (!found_any) {
        std::vector<std::string> all;
        for (size_t i = 0; i < n; ++i) {
            all.push_back(out->left[i].path);
            all.push_back(out->right[i].path);
        }
        *err = "the " + o.board.describe() + " was found in none of the " + std::to_string(2 * n) +
               " images: " + list_names(all, 2 * n);
        return 1;
    }
    if (int(out->pairs.size()) < o.min_views) {
        *err = fmt("only %zu of %zu pairs show the board in both images, --min-views is %d "
                   "(without it: %s)",
                   out->pairs.size(), n, o.min_views, list_names(missing_pairs).c_str());
        return 1;
    }
    return 0;
}

struct ViewSet {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img[2];
};

ViewSet view_set(const StereoResult &r, const std::vector<int> &pairs)
{
    ViewSet vs;
    for (int p : pairs) {
        std::vector<cv::Point3f> obj;
        std::vector<cv::Point2f> pl, pr;
        common_points(r.board, r.left[p].det, r.right[p].det, &obj, &pl, &pr);
        vs.obj.push_back(obj);
        vs.img[0].push_back(pl);
        vs.img[1].push_back(pr);
    }
    return vs;
}

double view_rms(const std::vector<cv::Point3f> &obj, const std::vector<cv::Point2f> &img,
                const cv::Mat &rvec, const cv::Mat &tvec, const cv::Mat &K, const cv::Mat &D,
                std::vector<cv::Point2f> *res)
{
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rvec, tvec, K, D, proj);
    double s = 0;
    for (size_t i = 0; i < img.size(); ++i) {
        cv::Point2f d = img[i] - proj[i];
        s += d.dot(d);
        if (res)
            res->push_back(d);
    }
    return img.empty() ? 0 : std::sqrt(s / img.size());
}

int solve(const StereoOptions &o, StereoResult *r, const std::vector<int> &pairs, bool final_solve,
          std::string *err, const Progress &progress)
{
    ViewSet vs = view_set(*r, pairs);
    int flags = o.estimate_k3 ? 0 : cv::CALIB_FIX_K3;
    cv::TermCriteria tc(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12);
    std::vector<cv::Mat> rv[2], tv[2];
    const char *side[2] = {"left", "right"};
    std::vector<double> per_view[2];
    for (int s = 0; s < 2; ++s) {
        cv::Mat K, D, sdi, sde, pve;
        try {
            r->cam[s].rms = cv::calibrateCamera(vs.obj, vs.img[s], r->size, K, D, rv[s], tv[s], sdi,
                                                sde, pve, flags, tc);
        } catch (const cv::Exception &e) {
            *err = std::string(side[s]) + " camera: calibration failed: " + e.err;
            return 1;
        }
        r->cam[s].K = K;
        r->cam[s].D = D.reshape(1, 1).colRange(0, 5).clone();
        r->cam[s].std_dev = sdi.reshape(1, 1).colRange(0, 8).clone();
        for (size_t v = 0; v < pairs.size(); ++v)
            per_view[s].push_back(pve.at<double>(int(v)));
        progress(fmt("%s camera: RMS %.4f px over %zu views, fx %.2f fy %.2f cx %.2f cy %.2f",
                     side[s], r->cam[s].rms, pairs.size(), K.at<double>(0, 0), K.at<double>(1, 1),
                     K.at<double>(0, 2), K.at<double>(1, 2)));
    }
    cv::Mat K1 = r->cam[0].K.clone(), D1 = r->cam[0].D.clone();
    cv::Mat K2 = r->cam[1].K.clone(), D2 = r->cam[1].D.clone();
    cv::Mat Rf, Tf, E, F, pve_f;
    cv::Mat Kr1 = K1.clone(), Dr1 = D1.clone(), Kr2 = K2.clone(), Dr2 = D2.clone();
    cv::Mat Rr, Tr, pve_r;
    try {
        r->rms_fixed = cv::stereoCalibrate(vs.obj, vs.img[0], vs.img[1], K1, D1, K2, D2, r->size,
                                           Rf, Tf, E, F, pve_f, cv::CALIB_FIX_INTRINSIC, tc);
        r->rms_refined =
            cv::stereoCalibrate(vs.obj, vs.img[0], vs.img[1], Kr1, Dr1, Kr2, Dr2, r->size, Rr, Tr,
                                E, F, pve_r, cv::CALIB_USE_INTRINSIC_GUESS | flags, tc);
    } catch (const cv::Exception &e) {
        *err = std::string("stereo calibration failed: ") + e.err;
        return 1;
    }
    progress(fmt("stereo: RMS %.4f px with fixed intrinsics, %.4f px refined", r->rms_fixed,
                 r->rms_refined));
    if (!final_solve) {
        // Outliers: a view's RMS far above the median, per view the worse
        // of each eye's own fit and the stereo fit with the intrinsics held
        // (one pose for both eyes: an image that does not belong with its
        // partner, e.g. through another lens, shows there even where a
        // per-camera pose could absorb most of it).
        std::vector<double> worst;
        for (size_t v = 0; v < pairs.size(); ++v)
            worst.push_back(std::max({per_view[0][v], per_view[1][v], pve_f.at<double>(int(v), 0),
                                      pve_f.at<double>(int(v), 1)}));
        double med = median(worst);
        for (size_t v = 0; v < pairs.size(); ++v)
            if (worst[v] > o.outlier_factor * med && worst[v] > o.outlier_min_px)
                r->outliers.push_back(pairs[v]);
    }
    if (!final_solve)
        return 0;
    r->fixed_written = o.fix_intrinsics;
    cv::Mat pve;
    if (o.fix_intrinsics) {
        r->R = Rf, r->T = Tf, r->rms_stereo = r->rms_fixed, pve = pve_f;
    } else {
        r->cam[0].K = Kr1, r->cam[0].D = Dr1.reshape(1, 1).colRange(0, 5).clone();
        r->cam[1].K = Kr2, r->cam[1].D = Dr2.reshape(1, 1).colRange(0, 5).clone();
        r->R = Rr, r->T = Tr, r->rms_stereo = r->rms_refined, pve = pve_r;
    }
    r->baseline_m = cv::norm(r->T);
    // Per view: each eye's RMS with the written intrinsics (left pose from
    // its own solvePnP, right = stereo extrinsics applied), and the stereo
    // RMS from stereoCalibrate.
    r->view_error.assign(pairs.size(), ViewError{});
    r->residual_left.clear();
    r->residual_right.clear();
    for (size_t v = 0; v < pairs.size(); ++v) {
        cv::Mat rvec, tvec;
        cv::solvePnP(vs.obj[v], vs.img[0][v], r->cam[0].K, r->cam[0].D, rvec, tvec);
        cv::Mat Rl;
        cv::Rodrigues(rvec, Rl);
        cv::Mat Rr2 = r->R * Rl, Tr2 = r->R * tvec + r->T, rvec_r;
        cv::Rodrigues(Rr2, rvec_r);
        ViewError &e = r->view_error[v];
        e.tilt_deg = std::acos(std::min(1.0, std::abs(Rl.at<double>(2, 2)))) * 180.0 / M_PI;
        e.left = view_rms(vs.obj[v], vs.img[0][v], rvec, tvec, r->cam[0].K, r->cam[0].D,
                          &r->residual_left);
        e.right = view_rms(vs.obj[v], vs.img[1][v], rvec_r, Tr2, r->cam[1].K, r->cam[1].D,
                           &r->residual_right);
        e.stereo = std::sqrt(0.5 * (pve.at<double>(int(v), 0) * pve.at<double>(int(v), 0) +
                                    pve.at<double>(int(v), 1) * pve.at<double>(int(v), 1)));
    }
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(r->cam[0].K, r->cam[0].D, r->cam[1].K, r->cam[1].D, r->size, r->R, r->T, R1,
                      R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
    r->cam[0].R_rect = R1, r->cam[0].P = P1;
    r->cam[1].R_rect = R2, r->cam[1].P = P2;
    // Steep views: in the emulated lab a set tilted ~35 deg left the
    // principal point ~1 px off however many views it had, ~45 deg a
    // third of that (docs/calibration.md, "What to photograph").
    int steep = 0;
    double steepest = 0;
    for (const ViewError &e : r->view_error) {
        steep += e.tilt_deg >= kSteepTiltDeg;
        steepest = std::max(steepest, e.tilt_deg);
    }
    const int want = std::max(kMinSteepViews, int(r->view_error.size() + 3) / 4);
    if (steep < want)
        r->notes.push_back(
            fmt("%d of %zu views are tilted %.0f deg or more (the steepest %.0f deg): add about "
                "%d more tilted ~45 deg about the board's rows and about its columns: flatter "
                "views leave the principal point poorly fixed (docs/calibration.md)",
                steep, r->view_error.size(), kSteepTiltDeg, steepest, want - steep));
    for (const std::string &n : r->notes)
        progress("note: " + n);
    return 0;
}

} // namespace

int calibrate_stereo(const StereoOptions &o, StereoResult *out, std::string *err,
                     const Progress &progress)
{
    StereoResult r;
    r.board = o.board;
    std::vector<cv::Mat> imgs[2];
    int rc = load_images(o, &r, imgs, err, progress);
    if (!rc)
        rc = detect_all(o, &r, imgs, err, progress);
    if (rc)
        return rc;
    // First solve on every pair: outliers. Second, the written one.
    if ((rc = solve(o, &r, r.pairs, false, err, progress)))
        return rc;
    std::vector<std::string> names;
    for (int p : r.outliers)
        names.push_back(r.left[p].name + "/" + r.right[p].name);
    r.used = r.pairs;
    if (!r.outliers.empty()) {
        progress(fmt("outlier views (RMS > %.1f x median): %s%s", o.outlier_factor,
                     list_names(names, 64).c_str(),
                     o.drop_outliers ? " -- dropped (--drop-outliers)"
                                     : " -- kept (use --drop-outliers to drop them)"));
        if (o.drop_outliers) {
            r.used.clear();
            for (int p : r.pairs)
                if (std::find(r.outliers.begin(), r.outliers.end(), p) == r.outliers.end())
                    r.used.push_back(p);
            r.outliers_dropped = true;
            if (int(r.used.size()) < o.min_views) {
                *err = fmt("after dropping %zu outlier views only %zu remain, --min-views is %d",
                           r.outliers.size(), r.used.size(), o.min_views);
                return 1;
            }
        }
    }
    if ((rc = solve(o, &r, r.used, true, err, progress)))
        return rc;
    *out = std::move(r);
    return 0;
}

} // namespace tars::calib
