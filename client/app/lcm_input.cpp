#include "lcm_input.hpp"

#include "tars_time.h"
#include "untrusted_decode.hpp"

#include <cmath>
#include <cstdio>

namespace tars::client
{

void LcmInput::subscribe(lcm::LCM &lcm)
{
    FrameReceiver::subscribe(lcm);
    lcm.subscribe("TARS_MASTER_ARM", &LcmInput::on_master, this);
    lcm.subscribe("TARS_STATUS", &LcmInput::on_status, this);
}

bool LcmInput::drain(lcm::LCM &lcm, int wait_ms)
{
    int h = lcm.handleTimeout(wait_ms);
    while (h > 0)
        h = lcm.handleTimeout(0);
    return h >= 0;
}

void LcmInput::on_master(const lcm::ReceiveBuffer *rb, const std::string &)
{
    tars::master_arm_t m;
    std::string why;
    bool ok = untrusted::decode_untrusted(rb->data, rb->data_size, &m, &why);
    if (ok && (m.num_joints < 0 || m.num_joints > kMaxWireJoints)) {
        ok = false;
        why = "master_arm_t: num_joints " + std::to_string(m.num_joints);
    }
    for (size_t i = 0; ok && i < m.q.size(); i++)
        if (!std::isfinite(m.q[i])) {
            ok = false;
            why = "master_arm_t: q is not finite";
        }
    if (!ok) {
        bad_master++;
        last_other_error = why;
        return;
    }
    last_master = std::move(m);
    have_master = true;
    master_rx_us = tars_mono_us();
}

void LcmInput::on_status(const lcm::ReceiveBuffer *rb, const std::string &)
{
    tars::server_status_t m;
    std::string why;
    if (!untrusted::decode_untrusted(rb->data, rb->data_size, &m, &why)) {
        bad_status++;
        last_other_error = why;
        return;
    }
    last_status = std::move(m);
    have_status = true;
    status_rx_us = tars_mono_us();
}

void log_bad_datagrams(const char *prog, FrameReceiver &rx)
{
    if (rx.bad_frames() > rx.errors_logged && rx.errors_logged < 5) {
        rx.errors_logged++;
        std::fprintf(stderr, "%s: skipped a bad TARS_STEREO datagram: %s\n", prog,
                     rx.last_error.c_str());
    }
}

} // namespace tars::client
