#include "calib/register_capture.hpp"

#include "frame_decode.hpp"
#include "frame_rx.hpp"
#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

namespace tars::calib
{

namespace
{

constexpr double kAtStopRad = 2e-3; // arrived: every joint within this

double now_s()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

double dist(const kin::JointVector &a, const kin::JointVector &b)
{
    return (a - b).cwiseAbs().maxCoeff();
}

} // namespace

struct RegCapture::Impl {
    bool have_joints = false;
    kin::JointVector joints = kin::JointVector::Zero();
    bool have_frame = false;
    tars::stereo_frame_t frame;
    int64_t frames = 0;

    // Raw, decoded as tars-client does (frame_rx.hpp: sizes checked against
    // the datagram, exceptions caught, joints finite); a bad one is skipped.
    void on_joints(const lcm::ReceiveBuffer *rb, const std::string &)
    {
        tars::joint_state_t m;
        if (!client::decode_joint_state(static_cast<const uint8_t *>(rb->data), rb->data_size, &m,
                                        nullptr) ||
            m.num_joints != 6)
            return;
        for (int j = 0; j < 6; ++j)
            joints[j] = m.q[size_t(j)];
        have_joints = true;
    }
    void on_stereo(const lcm::ReceiveBuffer *rb, const std::string &)
    {
        tars::stereo_frame_t m;
        if (!client::decode_stereo(static_cast<const uint8_t *>(rb->data), rb->data_size, &m,
                                   nullptr))
            return;
        frame = std::move(m);
        have_frame = true;
        ++frames;
    }
};

RegCapture::RegCapture(lcm::LCM *lcm) : impl_(new Impl), lcm_(lcm)
{
    lcm_->subscribe("TARS_JOINT_STATE", &Impl::on_joints, impl_);
    lcm_->subscribe("TARS_STEREO", &Impl::on_stereo, impl_);
}

RegCapture::~RegCapture()
{
    delete impl_;
}

bool RegCapture::joint_state(double timeout_s, kin::JointVector *q)
{
    impl_->have_joints = false;
    double end = now_s() + timeout_s;
    while (!impl_->have_joints && now_s() < end)
        lcm_->handleTimeout(50);
    if (impl_->have_joints)
        *q = impl_->joints;
    return impl_->have_joints;
}

bool RegCapture::frame_size(double timeout_s, cv::Size *size, std::string *err)
{
    impl_->have_frame = false;
    double end = now_s() + timeout_s;
    while (!impl_->have_frame && now_s() < end)
        lcm_->handleTimeout(50);
    if (!impl_->have_frame) {
        char b[64];
        std::snprintf(b, sizeof b, "no TARS_STEREO frame within %g s (--timeout)", timeout_s);
        *err = b;
        return false;
    }
    const auto &f = impl_->frame;
    if (f.left.width != f.right.width || f.left.height != f.right.height) {
        *err = "the left and right images differ in size";
        return false;
    }
    *size = cv::Size(f.left.width, f.left.height);
    return true;
}

std::vector<StopFrames> RegCapture::collect(const std::vector<kin::JointVector> &stops,
                                            int per_stop, const std::atomic<bool> &done,
                                            const std::atomic<bool> &stop)
{
    std::vector<StopFrames> out(stops.size());
    size_t at = 0;
    bool prev_at = false;
    double done_at = -1;
    while (at < stops.size() && !stop) {
        // The plan over (completed, or aborted before the last stop): the
        // frames already on their way for 1 s, then no more. The cameras go
        // on streaming, so waiting for a gap in them never ended after an
        // abort (test_calib_lab hung to its timeout after HEARTBEAT_LOST).
        if (done && done_at < 0)
            done_at = now_s();
        if (done_at >= 0 && now_s() - done_at > 1.0)
            break;
        impl_->have_frame = false;
        lcm_->handleTimeout(50);
        if (!impl_->have_frame)
            continue;
        const tars::stereo_frame_t &f = impl_->frame;
        if (f.joints.num_joints != 6)
            continue;
        kin::JointVector q;
        for (int j = 0; j < 6; ++j)
            q[j] = f.joints.q[size_t(j)];
        // Passed a stop without holding there (a frame gap): go on to the
        // one the arm is at.
        for (size_t k = at + 1; k < stops.size(); ++k)
            if (dist(q, stops[k]) < kAtStopRad) {
                at = k;
                prev_at = false;
                break;
            }
        bool here = dist(q, stops[at]) < kAtStopRad;
        if (here && prev_at) {
            cv::Mat bgr[2];
            std::string e;
            if (client::decode_image(f.left, "left", &bgr[0], &e) &&
                client::decode_image(f.right, "right", &bgr[1], &e)) {
                for (int s = 0; s < 2; ++s) {
                    cv::Mat g;
                    cv::cvtColor(bgr[s], g, cv::COLOR_BGR2GRAY);
                    out[at].grey[s].push_back(g);
                }
                out[at].q.push_back(q);
            } else {
                err_ = e;
            }
            if (int(out[at].q.size()) >= per_stop) {
                ++at;
                prev_at = false;
                continue;
            }
        }
        prev_at = here;
    }
    return out;
}

} // namespace tars::calib
