#include "stage_stamps.hpp"
#include "tars_time.h"

#include <algorithm>

#include "pattern_code.h"

namespace tars::latency
{

int64_t wall_to_mono_us(int64_t recv_utime)
{
    // recv_utime is CLOCK_REALTIME at receipt; carried over to the
    // monotonic clock by the current difference of the two.
    if (recv_utime <= 0)
        return tars_mono_us();
    int64_t age = wall_us() - recv_utime;
    return tars_mono_us() - std::max<int64_t>(0, age);
}

int64_t received_mono_us(const lcm::ReceiveBuffer *rbuf)
{
    return wall_to_mono_us(rbuf ? rbuf->recv_utime : 0);
}

int64_t decode_code_us(const cv::Mat &bgr)
{
    if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.rows < TARS_PCODE_ROWS)
        return 0;
    // The decoder's luma, (R + 2G + B) / 4, is the same for BGR and RGB.
    tars_pcode code;
    size_t len = bgr.step * static_cast<size_t>(bgr.rows);
    if (tars_pcode_decode(bgr.data, len, TARS_PCODE_FMT_RGB24, static_cast<uint32_t>(bgr.cols),
                          static_cast<uint32_t>(bgr.rows), static_cast<uint32_t>(bgr.step),
                          &code) != 0)
        return 0;
    return code.timestamp_us;
}

StageReporter::StageReporter(lcm::LCM *lcm) : lcm_(lcm), pinger_(lcm), name_(process_name()) {}

void StageReporter::begin(const tars::stereo_frame_t &f, int64_t received_us)
{
    s_ = tars::latency_stamps_t{};
    s_.client = name_;
    s_.pair_id = f.pair_id;
    s_.capture_us = std::max(f.left.capture_us, f.right.capture_us);
    s_.publish_us = f.publish_us;
    s_.received_us = received_us;
}

void StageReporter::composited(int64_t us, const cv::Mat &left_bgr)
{
    s_.composited_us = us;
    s_.code_capture_us = decode_code_us(left_bgr);
}

void StageReporter::publish()
{
    if (!s_.received_us)
        return;
    OffsetEstimate e = pinger_.estimate();
    s_.clock_offset_us = e.valid ? e.offset_us : 0;
    s_.clock_uncertainty_us = e.valid ? e.uncertainty_us : -1;
    s_.utime = wall_us();
    lcm_->publish(kStampsChannel, &s_);
    s_.received_us = 0;
}

} // namespace tars::latency
