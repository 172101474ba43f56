#include "lcm_input.hpp"

#include "tars_time.h"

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

void LcmInput::on_master(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::master_arm_t *m)
{
    last_master = *m;
    have_master = true;
    master_rx_us = tars_mono_us();
}

void LcmInput::on_status(const lcm::ReceiveBuffer *, const std::string &,
                         const tars::server_status_t *m)
{
    last_status = *m;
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
