#include "eye_worker.hpp"

#include <pthread.h>

#include "tars_time.h"

namespace tars::client
{

std::unique_ptr<EyeWorker> EyeWorker::start(const std::string &gl,
                                            const tars::render::CameraModel &cam, std::string *err)
{
    std::unique_ptr<EyeWorker> w(new EyeWorker());
    try {
        w->thread_ = std::thread(&EyeWorker::run, w.get(), gl, cam);
    } catch (const std::system_error &e) {
        *err = std::string("cannot start the eye thread: ") + e.what();
        return nullptr;
    }
    std::unique_lock<std::mutex> lk(w->mu_);
    w->cv_.wait(lk, [&] { return w->state_ != State::kStarting; });
    if (w->state_ == State::kFailed) {
        *err = w->err_;
        lk.unlock();
        w->thread_.join();
        return nullptr;
    }
    return w;
}

EyeWorker::~EyeWorker()
{
    if (!thread_.joinable())
        return;
    {
        std::unique_lock<std::mutex> lk(mu_);
        cv_.wait(lk, [&] { return state_ != State::kPosted; });
        state_ = State::kQuit;
    }
    cv_.notify_all();
    thread_.join();
}

void EyeWorker::post(const tars::render::CameraModel *cam,
                     const std::vector<tars::render::DrawItem> *items, tars::render::Overlay *out,
                     cv::Mat *frame)
{
    {
        std::lock_guard<std::mutex> lk(mu_);
        cam_ = cam;
        items_ = items;
        out_ = out;
        frame_ = frame;
        state_ = State::kPosted;
    }
    cv_.notify_all();
}

bool EyeWorker::wait(std::string *err, int64_t *rendered_us)
{
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait(lk, [&] { return state_ == State::kDone; });
    state_ = State::kIdle;
    if (!ok_ && err)
        *err = err_;
    if (rendered_us)
        *rendered_us = rendered_us_;
    return ok_;
}

void EyeWorker::run(std::string gl, tars::render::CameraModel cam)
{
    pthread_setname_np(pthread_self(), "tars-eye");
    std::string why;
    std::unique_ptr<tars::render::Renderer> r;
    if (auto ctx = tars::render::make_gl_context(gl, cam.width, cam.height, &why)) {
        r = std::make_unique<tars::render::Renderer>(std::move(ctx));
        // Built now, as for the calling thread's eye: the first frame is
        // not slow, and a bad calibration fails at start-up.
        if (!r->distortion_map(cam, &why)) {
            why = cam.info_path + ": " + why;
            r.reset();
        }
    }
    std::unique_lock<std::mutex> lk(mu_);
    if (!r) {
        err_ = why;
        state_ = State::kFailed;
        cv_.notify_all();
        return;
    }
    state_ = State::kIdle;
    cv_.notify_all();
    for (;;) {
        cv_.wait(lk, [&] { return state_ == State::kPosted || state_ == State::kQuit; });
        if (state_ == State::kQuit)
            break;
        lk.unlock();
        std::string e;
        bool ok = r->draw(*cam_, *items_, out_, &e);
        int64_t t = tars_mono_us();
        if (ok && frame_)
            ok = tars::render::composite(*frame_, *out_, &e);
        lk.lock();
        rendered_us_ = t;
        ok_ = ok;
        err_ = ok ? std::string() : e;
        state_ = State::kDone;
        cv_.notify_all();
    }
    lk.unlock();
    r.reset(); // the GL context goes with the thread that used it
}

} // namespace tars::client
