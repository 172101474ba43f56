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

#include "tars/joint_state_t.hpp"
#include "tars/master_arm_t.hpp"
#include "tars/server_status_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client {

int64_t mono_us(); // CLOCK_MONOTONIC, the clock of the server's capture_us on one host

struct LcmInput {
    std::unique_ptr<tars::stereo_frame_t> latest; // taken by the pipeline
    int64_t latest_rx_us = 0;
    tars::joint_state_t last_joints;
    bool have_joints = false;
    int64_t joints_rx_us = 0;
    tars::master_arm_t last_master;
    bool have_master = false;
    int64_t master_rx_us = 0;
    tars::server_status_t last_status;
    bool have_status = false;
    int64_t status_rx_us = 0;
    long received = 0, superseded = 0;

    // Subscribes TARS_STEREO, TARS_JOINT_STATE, TARS_MASTER_ARM, TARS_STATUS.
    void subscribe(lcm::LCM &lcm);
    // Handles everything queued, waiting up to wait_ms for the first message.
    // False when LCM's receive failed.
    bool drain(lcm::LCM &lcm, int wait_ms);

    void on_stereo(const lcm::ReceiveBuffer *, const std::string &, const tars::stereo_frame_t *m);
    void on_joints(const lcm::ReceiveBuffer *, const std::string &, const tars::joint_state_t *m);
    void on_master(const lcm::ReceiveBuffer *, const std::string &, const tars::master_arm_t *m);
    void on_status(const lcm::ReceiveBuffer *, const std::string &,
                   const tars::server_status_t *m);
};

} // namespace tars::client
