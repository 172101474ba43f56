#include "calib_test_support.hpp"

#include "proc_util.h"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace calib_test {

Rig default_rig()
{
    Rig r;
    r.cam[0].K << 612.0, 0.0, 322.5, 0.0, 608.0, 236.0, 0.0, 0.0, 1.0;
    r.cam[0].dist = {-0.21, 0.08, 0.0009, -0.0006, 0.0};
    r.cam[1].K << 618.0, 0.0, 316.0, 0.0, 615.5, 243.0, 0.0, 0.0, 1.0;
    r.cam[1].dist = {-0.18, 0.05, -0.0004, 0.0007, 0.0};
    r.T_right_left.linear() =
        (Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(-0.01, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    r.T_right_left.translation() = Eigen::Vector3d(-0.12, 0.002, 0.001);
    return r;
}

namespace {

// The board and `border` squares of its white margin beyond the outer
// inner corners (2: the whole plate) inside both images, margin_px from the
// edges (pinhole, which errs inwards for barrel distortion).
bool in_both(const Rig &rig, const tars::calib::Board &b, const Eigen::Isometry3d &T_left_board,
             double border = 2.0, double margin_px = 30.0)
{
    const double s = b.square;
    for (double x : {-border * s, (b.cols - 1 + border) * s})
        for (double y : {-border * s, (b.rows - 1 + border) * s})
            for (int e = 0; e < 2; ++e) {
                Eigen::Vector3d X = (e ? rig.T_right_left * T_left_board : T_left_board) * Eigen::Vector3d(x, y, 0);
                if (X.z() <= 0.1)
                    return false;
                Eigen::Vector3d p = rig.cam[e].K * (X / X.z());
                if (p.x() < margin_px || p.y() < margin_px || p.x() > rig.cam[e].w - margin_px ||
                    p.y() > rig.cam[e].h - margin_px)
                    return false;
            }
    return true;
}

} // namespace

std::vector<Eigen::Isometry3d> board_poses(const tars::calib::Board &b, int n, unsigned seed,
                                           const Rig &rig)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<Eigen::Isometry3d> out;
    const Eigen::Vector3d centre(0.5 * (b.cols - 1) * b.square, 0.5 * (b.rows - 1) * b.square, 0);
    while (int(out.size()) < n) {
        double z = 0.45 + 0.35 * (0.5 + 0.5 * u(rng));
        // Spread over the whole image (the distortion needs the corners),
        // kept only where both cameras see the whole plate.
        Eigen::Vector3d c(0.35 * u(rng) * z, 0.3 * u(rng) * z, z);
        Eigen::Matrix3d R = (Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = R;
        T.translation() = c - R * centre;
        if (in_both(rig, b, T))
            out.push_back(T);
    }
    return out;
}

std::vector<Eigen::Isometry3d> capture_poses(const tars::calib::Board &b, const Rig &rig,
                                             int tilts_per_position)
{
    const Eigen::Vector3d centre(0.5 * (b.cols - 1) * b.square, 0.5 * (b.rows - 1) * b.square, 0);
    // rad: about one axis (~45 deg), about both (~32 deg each). ~35 deg
    // (0.6) left the principal point ~1 px off, repeatably over noise
    // seeds and 144 views: the detector's small per-corner error grows with
    // the tilt, and only steeper views outweigh it (docs/calibration.md).
    const double t = 0.8, d = 0.56;
    const double tilt[6][2] = {{t, 0}, {0, t}, {-t, 0}, {0, -t}, {d, d}, {-d, d}};
    std::vector<Eigen::Isometry3d> out;
    int k = 0;
    for (double z : {0.55, 0.7, 0.85})
        for (int gy = -1; gy <= 1; ++gy)
            for (int gx = -1; gx <= 1; ++gx, ++k)
                for (int m = 0; m < tilts_per_position; ++m) {
                    // A second tilt at a position is the one three steps on
                    // (the opposite sense about the other axis).
                    const double *a = tilt[(k + 3 * m) % 6];
                    Eigen::Matrix3d R = (Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX()) *
                                         Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
                                         Eigen::AngleAxisd(0.15 * ((k % 3) - 1), Eigen::Vector3d::UnitZ()))
                                            .toRotationMatrix();
                    for (double f = 1.0; f > 0.05; f *= 0.9) {
                        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
                        T.linear() = R;
                        T.translation() = Eigen::Vector3d(0.4 * gx * f * z, 0.32 * gy * f * z, z) - R * centre;
                        // Near the edges: the plate's outer half-square
                        // of white may reach within 10 px of them (the
                        // distortion is strongest there).
                        if (in_both(rig, b, T, 1.5, 10.0)) {
                            out.push_back(T);
                            break;
                        }
                    }
                }
    return out;
}

void render_pairs(const Rig &rig, const tars::calib::Board &b,
                  const std::vector<Eigen::Isometry3d> &T_left_board, const std::string &dir,
                  double sigma, unsigned seed)
{
    tars::calib::TargetFace face(b);
    tars::calib::RayMap rays[2];
    for (int s = 0; s < 2; ++s)
        rays[s] = tars::calib::make_ray_map(rig.cam[s].K, rig.cam[s].dist, rig.cam[s].w,
                                            rig.cam[s].h, 3);
    cv::RNG rng(seed);
    for (size_t k = 0; k < T_left_board.size(); ++k) {
        for (int s = 0; s < 2; ++s) {
            Eigen::Isometry3d T = s ? rig.T_right_left * T_left_board[k] : T_left_board[k];
            cv::Mat img = tars::calib::render_target_image(rays[s], face, T);
            if (sigma > 0) {
                cv::Mat n(img.size(), CV_16S);
                rng.fill(n, cv::RNG::NORMAL, 0, sigma);
                cv::Mat f;
                img.convertTo(f, CV_16S);
                f += n;
                f.convertTo(img, CV_8U);
            }
            char name[64];
            std::snprintf(name, sizeof name, "/%s%02zu.png", s ? "right" : "left", k + 1);
            cv::imwrite(dir + name, img);
        }
    }
}

std::string make_tmpdir()
{
    char t[] = "/tmp/tars-calib-test-XXXXXX";
    return mkdtemp(t) ? t : "";
}

bool exists(const std::string &path)
{
    struct stat st;
    return stat(path.c_str(), &st) == 0;
}

int run(const std::vector<std::string> &args, std::string *out, int timeout_ms)
{
    std::vector<std::string> a = args;
    std::vector<char *> argv;
    for (auto &s : a)
        argv.push_back(s.data());
    argv.push_back(nullptr);
    test_proc_t p;
    if (test_proc_start(&p, argv.data(), nullptr, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) < 0)
        return -1;
    std::string text;
    char line[4096];
    for (;;) {
        int rc = test_proc_wait_line(&p, "", timeout_ms, line, sizeof line);
        if (rc != 0)
            break;
        text += line;
        text += "\n";
    }
    int rc = test_proc_wait(&p, timeout_ms);
    if (rc == -ETIMEDOUT)
        rc = test_proc_stop(&p, 2000), rc = -ETIMEDOUT;
    if (out)
        *out = text;
    return rc;
}

std::string slurp(const std::string &path)
{
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

Eigen::Isometry3d look_at(const Eigen::Vector3d &c, const Eigen::Vector3d &at)
{
    Eigen::Vector3d z = (at - c).normalized(), x = z.cross(Eigen::Vector3d::UnitZ()).normalized(),
                    y = z.cross(x);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().row(0) = x, T.linear().row(1) = y, T.linear().row(2) = z;
    T.translation() = -T.linear() * c;
    return T;
}


void moved_lab_cameras(Eigen::Isometry3d T[2])
{
    const Eigen::Vector3d c(1.70, -1.15, 1.30), at(0.40, 0.05, 0.70);
    T[0] = look_at(c, at);
    const Eigen::Vector3d right = T[0].linear().row(0).transpose();
    T[1] = look_at(c + 0.12 * right, at + 0.12 * right);
}

} // namespace calib_test
