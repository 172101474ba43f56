#include "lcm_input.hpp"

#include "tars_time.h"

namespace tars::client {

int64_t mono_us() { return tars_mono_us(); } // the one clock (proto/base/tars_time.h)

void LcmInput::subscribe(lcm::LCM &lcm)
{
    lcm.subscribe("TARS_STEREO", &LcmInput::on_stereo, this);
    lcm.subscribe("TARS_JOINT_STATE", &LcmInput::on_joints, this);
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

void LcmInput::on_stereo(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::stereo_frame_t *m)
{
    received++;
    if (latest)
        superseded++;
    latest = std::make_unique<tars::stereo_frame_t>(*m);
    latest_rx_us = mono_us();
}

void LcmInput::on_joints(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::joint_state_t *m)
{
    last_joints = *m;
    have_joints = true;
    joints_rx_us = mono_us();
}

void LcmInput::on_master(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::master_arm_t *m)
{
    last_master = *m;
    have_master = true;
    master_rx_us = mono_us();
}

void LcmInput::on_status(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::server_status_t *m)
{
    last_status = *m;
    have_status = true;
    status_rx_us = mono_us();
}

} // namespace tars::client
