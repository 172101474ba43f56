#include "log_replay.hpp"

#include "frame_rx.hpp"

namespace tars::client
{

bool LogReplay::open(const std::string &path, double seek_s, std::string *err)
{
    return log_.open(path, err) && log_.seek_seconds(seek_s, err);
}

int LogReplay::next(const std::function<void(const tars::joint_state_t &)> &on_joints,
                    tars::stereo_frame_t *frame, int64_t *logged_us,
                    std::vector<std::string> *warnings)
{
    tars::latency::LogEventView ev;
    std::string err;
    for (;;) {
        int r = log_.next(&ev, &err);
        if (r == 0)
            return 0;
        if (r < 0) {
            damaged_ = true;
            warnings->push_back(err);
            if (r == -1)
                return 0;
        }
        auto undecodable = [&](const char *type) {
            damaged_ = true;
            warnings->push_back(log_.path() + ": " + ev.channel + " event at offset " +
                                std::to_string(ev.offset) + " (" + std::to_string(ev.size) +
                                " bytes) does not decode as " + type + "; skipped");
        };
        // The live client's own checked decoders (frame_rx.hpp): a pair it
        // would drop live is dropped here too.
        const auto *bytes = static_cast<const uint8_t *>(ev.data);
        std::string why;
        if (ev.channel == "TARS_JOINT_STATE") {
            tars::joint_state_t js;
            if (decode_joint_state(bytes, static_cast<size_t>(ev.size), &js, &why))
                on_joints(js);
            else
                undecodable(("joint_state_t (" + why + ")").c_str());
        } else if (ev.channel == "TARS_STEREO") {
            if (check_stereo_wire(bytes, static_cast<size_t>(ev.size), &why) &&
                decode_stereo(bytes, static_cast<size_t>(ev.size), frame, &why) &&
                joints_finite(frame->joints)) {
                *logged_us = ev.timestamp_us;
                return 1;
            }
            undecodable(
                ("stereo_frame_t (" + (why.empty() ? "joints not finite" : why) + ")").c_str());
        }
    }
}

} // namespace tars::client
