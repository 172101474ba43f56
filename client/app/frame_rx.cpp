#include "frame_rx.hpp"
#include "tars_time.h"
#include "untrusted_decode.hpp"

#include <cmath>

namespace tars::client
{

namespace
{

// LCM's encoding: big-endian, an 8-byte fingerprint, then the fields in
// declaration order; nested structs carry no fingerprint of their own.
constexpr size_t kHash = 8;
constexpr size_t kStereoHead = 8 + 8 + 8 + 8 + 4 + 4;        // utime .. dropped_pairs
constexpr size_t kImageHead = 8 + 8 + 4 + 2 + 2 + 4 + 1 + 4; // capture_us .. size
constexpr size_t kImageSizeAt = kImageHead - 4;
constexpr size_t kJointsHead = 8 + 8 + 8 + 4 + 1 + 4 + 1; // utime .. num_joints
constexpr size_t kJointsCountAt = kJointsHead - 1;

int64_t be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v = v << 8 | p[i];
    return static_cast<int64_t>(v);
}

int32_t be32(const uint8_t *p)
{
    return static_cast<int32_t>(uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 |
                                uint32_t(p[3]));
}

bool fail(std::string *why, const std::string &what)
{
    if (why)
        *why = what;
    return false;
}

bool check_hash(const uint8_t *data, size_t len, int64_t want, const char *type, std::string *why)
{
    if (len < kHash)
        return fail(why, std::string(type) + ": " + std::to_string(len) +
                             " bytes, shorter than a fingerprint");
    if (be64(data) != want)
        return fail(why, std::string(type) + ": fingerprint is not " + type + "'s");
    return true;
}

// One image_t at *off: its fixed part, then size bytes of data.
bool walk_image(const uint8_t *data, size_t len, size_t *off, const char *eye, std::string *why)
{
    if (len - *off < kImageHead)
        return fail(why, std::string("stereo_frame_t: ") + eye + " image header truncated");
    int32_t size = be32(data + *off + kImageSizeAt);
    *off += kImageHead;
    if (size < 0 || static_cast<size_t>(size) > len - *off)
        return fail(why, std::string("stereo_frame_t: ") + eye + ".size " + std::to_string(size) +
                             " but " + std::to_string(len - *off) + " bytes left in the datagram");
    *off += static_cast<size_t>(size);
    return true;
}

bool walk_joints(const uint8_t *data, size_t len, size_t *off, const char *type, std::string *why)
{
    if (len - *off < kJointsHead)
        return fail(why, std::string(type) + ": joint state truncated");
    int n = static_cast<int8_t>(data[*off + kJointsCountAt]);
    *off += kJointsHead;
    if (n < 0 || n > kMaxWireJoints)
        return fail(why, std::string(type) + ": num_joints " + std::to_string(n) + " is not 0.." +
                             std::to_string(kMaxWireJoints));
    size_t rest = 16 * static_cast<size_t>(n) + 8; // q, qd, gripper
    if (len - *off < rest)
        return fail(why, std::string(type) + ": num_joints " + std::to_string(n) +
                             " but the datagram ends before q/qd/gripper");
    *off += rest;
    return true;
}

bool exact_end(size_t off, size_t len, const char *type, std::string *why)
{
    if (off != len)
        return fail(why, std::string(type) + ": " + std::to_string(len - off) +
                             " bytes after the end of the message");
    return true;
}

} // namespace

bool check_stereo_wire(const uint8_t *data, size_t len, std::string *why)
{
    if (!check_hash(data, len, tars::stereo_frame_t::getHash(), "stereo_frame_t", why))
        return false;
    size_t off = kHash;
    if (len - off < kStereoHead)
        return fail(why, "stereo_frame_t: header truncated");
    off += kStereoHead;
    return walk_image(data, len, &off, "left", why) && walk_image(data, len, &off, "right", why) &&
           walk_joints(data, len, &off, "stereo_frame_t", why) &&
           exact_end(off, len, "stereo_frame_t", why);
}

bool check_joint_state_wire(const uint8_t *data, size_t len, std::string *why)
{
    if (!check_hash(data, len, tars::joint_state_t::getHash(), "joint_state_t", why))
        return false;
    size_t off = kHash;
    return walk_joints(data, len, &off, "joint_state_t", why) &&
           exact_end(off, len, "joint_state_t", why);
}

bool joints_finite(const tars::joint_state_t &js)
{
    if (js.num_joints < 0 || js.num_joints > kMaxWireJoints ||
        js.q.size() != size_t(js.num_joints) || js.qd.size() != size_t(js.num_joints))
        return false;
    for (int i = 0; i < js.num_joints; i++)
        if (!std::isfinite(js.q[size_t(i)]) || !std::isfinite(js.qd[size_t(i)]))
            return false;
    return std::isfinite(js.gripper);
}

bool decode_stereo(const uint8_t *data, size_t len, tars::stereo_frame_t *out, std::string *why)
{
    if (!check_stereo_wire(data, len, why) || !untrusted::decode_whole(data, len, out, why))
        return false;
    if (!joints_finite(out->joints))
        return fail(why, "stereo_frame_t: joints are not finite numbers");
    return true;
}

bool decode_joint_state(const uint8_t *data, size_t len, tars::joint_state_t *out, std::string *why)
{
    if (!check_joint_state_wire(data, len, why) || !untrusted::decode_whole(data, len, out, why))
        return false;
    if (!joints_finite(*out))
        return fail(why, "joint_state_t: joints are not finite numbers");
    return true;
}

void FrameReceiver::subscribe(lcm::LCM &lcm)
{
    lcm.subscribe("TARS_STEREO", &FrameReceiver::on_stereo, this);
    lcm.subscribe("TARS_JOINT_STATE", &FrameReceiver::on_joints, this);
}

void FrameReceiver::on_stereo(const lcm::ReceiveBuffer *rb, const std::string &)
{
    received++;
    auto f = std::make_unique<tars::stereo_frame_t>();
    std::string why;
    const auto *data = static_cast<const uint8_t *>(rb->data);
    if (!check_stereo_wire(data, rb->data_size, &why) ||
        !untrusted::decode_whole(data, rb->data_size, f.get(), &why)) {
        undecodable++;
        bad_since_good++;
        last_error = why;
        return;
    }
    if (!joints_finite(f->joints)) {
        bad_joints++;
        bad_since_good++;
        last_error = "stereo_frame_t: pair " + std::to_string(f->pair_id) +
                     ": joints are not finite numbers";
        return;
    }
    if (latest)
        superseded++;
    latest = std::move(f);
    latest_recv_utime = rb->recv_utime;
    latest_rx_us = tars_mono_us();
    bad_since_good = 0;
}

void FrameReceiver::on_joints(const lcm::ReceiveBuffer *rb, const std::string &)
{
    tars::joint_state_t js;
    std::string why;
    if (!decode_joint_state(static_cast<const uint8_t *>(rb->data), rb->data_size, &js, &why)) {
        bad_joint_state++;
        last_error = why;
        return;
    }
    last_joints = std::move(js);
    have_joints = true;
    joints_rx_us = tars_mono_us();
}

} // namespace tars::client
