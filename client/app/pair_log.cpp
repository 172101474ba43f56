#include "pair_log.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace tars::client
{

PairLog::~PairLog()
{
    if (f_)
        std::fclose(f_);
}

bool PairLog::open(const std::string &path, std::string *err)
{
    f_ = std::fopen(path.c_str(), "w");
    path_ = path;
    if (!f_) {
        *err = path + ": " + std::strerror(errno);
        return false;
    }
    std::fprintf(f_, "pair_id,left_capture_us,right_capture_us,left_sequence,right_sequence,"
                     "skew_us,paired_us,publish_us,composited_us,joints_sample_us,"
                     "q1,q2,q3,q4,q5,q6,gripper,reg_left_px,reg_right_px,png\n");
    return std::fflush(f_) == 0;
}

bool PairLog::append(const tars::stereo_frame_t &f, const tars::joint_state_t *js,
                     int64_t composited_us, bool png, std::string *err, const double *reg_px)
{
    char reg[64] = ",";
    if (reg_px)
        for (int e = 0, n = 0; e < 2; e++)
            n += std::isnan(reg_px[e])
                     ? std::snprintf(reg + n, sizeof reg - n, e ? "," : "")
                     : std::snprintf(reg + n, sizeof reg - n, e ? ",%.3f" : "%.3f", reg_px[e]);
    std::fprintf(f_, "%lld,%lld,%lld,%d,%d,%d,%lld,%lld,%lld,", static_cast<long long>(f.pair_id),
                 static_cast<long long>(f.left.capture_us),
                 static_cast<long long>(f.right.capture_us), f.left.sequence, f.right.sequence,
                 f.skew_us, static_cast<long long>(f.paired_us),
                 static_cast<long long>(f.publish_us), static_cast<long long>(composited_us));
    if (js) {
        std::fprintf(f_, "%lld", static_cast<long long>(js->sample_us));
        for (int i = 0; i < 6; i++)
            std::fprintf(f_, ",%.17g", js->q[i]);
        std::fprintf(f_, ",%.17g,%s,%d\n", js->gripper, reg, png ? 1 : 0);
    } else {
        std::fprintf(f_, ",,,,,,,,%s,%d\n", reg, png ? 1 : 0);
    }
    // Flushed per line: the file is complete up to the last pair even when
    // the client is stopped by a signal.
    if (std::fflush(f_) != 0) {
        *err = path_ + ": " + std::strerror(errno);
        return false;
    }
    return true;
}

} // namespace tars::client
