// The client's receiving end of TARS_STEREO and TARS_JOINT_STATE, decoding
// untrusted bytes as tars-server does: raw subscriptions, every size in the
// message checked against the datagram before the generated decoder can
// allocate anything, exceptions caught, non-finite joints refused. A bad
// message is counted by reason and dropped; nothing else changes (the last
// good frame and joint state stay). Issue 14: one datagram used to end the
// client (a negative size -> std::length_error; 0x7fffffff -> 2.2 GB).
//
//   tars::client::FrameReceiver rx;
//   rx.subscribe(lcm);
//   ... lcm.handleTimeout(...); if (rx.latest) use(*rx.latest);
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client
{

// Largest joint count a message may carry (the PUMA has 6; URDF arms up to 16).
constexpr int kMaxWireJoints = 16;

// Checks that `data` is exactly one encoded message of that type: its
// fingerprint, and every variable-length field's count non-negative and
// within what is left of the datagram (walking the layout of proto/*.lcm).
// False with *why naming the field. Allocates nothing.
bool check_stereo_wire(const uint8_t *data, size_t len, std::string *why);
bool check_joint_state_wire(const uint8_t *data, size_t len, std::string *why);

// check_*_wire, then the generated decoder (exceptions caught), then every
// joint value finite. False with *why.
bool decode_stereo(const uint8_t *data, size_t len, tars::stereo_frame_t *out, std::string *why);
bool decode_joint_state(const uint8_t *data, size_t len, tars::joint_state_t *out,
                        std::string *why);

// True when q, qd and gripper are all finite (num_joints in 0..kMaxWireJoints).
bool joints_finite(const tars::joint_state_t &js);

struct FrameReceiver {
    std::unique_ptr<tars::stereo_frame_t> latest; // newest good pair, not yet taken
    int64_t latest_recv_utime = 0;                // LCM's wall-clock receive time of it
    int64_t latest_rx_us = 0;                     // CLOCK_MONOTONIC when it arrived
    tars::joint_state_t last_joints;              // newest good TARS_JOINT_STATE
    bool have_joints = false;
    int64_t joints_rx_us = 0;
    long received = 0, superseded = 0;
    long undecodable = 0;     // TARS_STEREO that failed check/decode
    long bad_joints = 0;      // TARS_STEREO whose joints were not finite
    long bad_joint_state = 0; // TARS_JOINT_STATE undecodable or not finite
    long bad_since_good = 0;  // bad TARS_STEREO after the newest good one (HUD: STALE)
    std::string last_error;   // the latest reason, for a log line
    long errors_logged = 0;   // how many reasons the caller printed (it caps them)

    void subscribe(lcm::LCM &lcm);
    void on_stereo(const lcm::ReceiveBuffer *rb, const std::string &channel);
    void on_joints(const lcm::ReceiveBuffer *rb, const std::string &channel);
    // All frames dropped as bad so far (for the HUD and the summary).
    long bad_frames() const
    {
        return undecodable + bad_joints;
    }
};

} // namespace tars::client
