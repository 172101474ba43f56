// The client's side of tars-latency: the stage timestamps of one rendered
// pair, collected along the frame loop and re-published on TARS_LATENCY
// (latency_stamps_t), with the client's clock offset to the server and the
// capture time read back from the emulator's pattern code in the
// composited image (glass-to-glass without trusting any timestamp).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "clock_sync.hpp"
#include "tars_time.h"
#include "tars/latency_stamps_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::latency
{

inline constexpr const char *kStampsChannel = "TARS_LATENCY";

// CLOCK_MONOTONIC µs of the moment LCM received a message, from the wall
// clock stamp LCM puts in every ReceiveBuffer.
int64_t received_mono_us(const lcm::ReceiveBuffer *rbuf);
// The same from LCM's wall-clock receive stamp (0: now).
int64_t wall_to_mono_us(int64_t recv_utime);

// The capture timestamp coded into the top rows of a BGR/RGB image by
// tars-v4l2emu (pattern_code.h), or 0 when there is none.
int64_t decode_code_us(const cv::Mat &bgr);

class StageReporter
{
  public:
    // lcm: the client's handle; pings go out on it and pongs come back on
    // it, so the caller's loop must keep handling it and call tick().
    explicit StageReporter(lcm::LCM *lcm);
    void tick()
    {
        pinger_.tick();
    }
    // A new pair is being processed: its server stamps and receive time.
    void begin(const tars::stereo_frame_t &f, int64_t received_us);
    void decoded()
    {
        s_.decoded_us = tars_mono_us();
    }
    void rendered(int64_t us)
    {
        s_.rendered_us = us;
    }
    // Composited at `us`; reads the pattern code from the left image.
    void composited(int64_t us, const cv::Mat &left_bgr);
    void displayed(int64_t us)
    {
        s_.displayed_us = us;
    }
    // Publishes the stamps of the current pair (once per pair).
    void publish();
    OffsetEstimate offset() const
    {
        return pinger_.estimate();
    }

  private:
    lcm::LCM *lcm_;
    ClockPinger pinger_;
    tars::latency_stamps_t s_{};
    std::string name_;
};

} // namespace tars::latency
