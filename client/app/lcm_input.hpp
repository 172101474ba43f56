// The receive stage of the client's frame pipeline: LCM subscriptions that
// keep only the newest stereo pair (rendering is slower than the camera, and
// a queue of stale pairs is worth less than the latest one), the newest
// joint state, master-arm sample and server status, each with the client's
// monotonic receive time so the operator can be told how old it is.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <memory>
#include <string>

#include "frame_rx.hpp"
#include "tars_time.h"
#include "tars/joint_state_t.hpp"
#include "tars/master_arm_t.hpp"
#include "tars/server_status_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client
{

// TARS_STEREO and TARS_JOINT_STATE are decoded as untrusted bytes
// (FrameReceiver, frame_rx.hpp: raw subscriptions, sizes checked, bad
// messages counted and dropped), and so are the master arm and the server
// status (untrusted_decode.hpp); each keeps only its newest sample.
struct LcmInput : FrameReceiver {
    tars::master_arm_t last_master;
    bool have_master = false;
    int64_t master_rx_us = 0;
    tars::server_status_t last_status;
    bool have_status = false;
    int64_t status_rx_us = 0;

    // Subscribes TARS_STEREO, TARS_JOINT_STATE, TARS_MASTER_ARM, TARS_STATUS.
    void subscribe(lcm::LCM &lcm);
    // Handles everything queued, waiting up to wait_ms for the first message.
    // False when LCM's receive failed.
    bool drain(lcm::LCM &lcm, int wait_ms);

    // Raw handlers (untrusted_decode.hpp): a lying datagram is counted in
    // bad_master / bad_status and dropped; the last good sample stays.
    long bad_master = 0, bad_status = 0;
    std::string last_other_error;
    void on_master(const lcm::ReceiveBuffer *rb, const std::string &channel);
    void on_status(const lcm::ReceiveBuffer *rb, const std::string &channel);
};

// Prints the reason of each new bad TARS_STEREO datagram, the first five
// (then only the summary counts them).
void log_bad_datagrams(const char *prog, FrameReceiver &rx);

} // namespace tars::client
