// One eye's overlay rendered on a thread of its own, so that both eyes of a
// stereo pair render at once on a 2-core machine (StereoOverlay draws the
// left eye on the calling thread meanwhile). The thread owns its GL context
// and Renderer from start to end: every GL call for this eye is made on it.
//
//   auto w = EyeWorker::start("osmesa", right_cam, &err);   // null + err
//   w->post(&right_cam, &items, &overlay_right, &right_bgr); // returns at once
//   ... draw and composite the left eye ...
//   if (!w->wait(&err, &rendered_us)) ...                   // the right is done
//
// post() and wait() alternate, from one thread; what post() points at must
// stay unchanged until wait() returns.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "render/camera_model.hpp"
#include "render/renderer.hpp"

namespace tars::client
{

class EyeWorker
{
  public:
    // Starts the thread: a `gl` context of cam's size, its Renderer and
    // cam's distortion map are made there. Null + *err when they fail.
    static std::unique_ptr<EyeWorker> start(const std::string &gl,
                                            const tars::render::CameraModel &cam, std::string *err);
    ~EyeWorker(); // finishes a posted draw, then ends the thread
    EyeWorker(const EyeWorker &) = delete;
    EyeWorker &operator=(const EyeWorker &) = delete;

    // Draws items for cam into *out, then (frame not null) composites *out
    // over *frame (render::composite).
    void post(const tars::render::CameraModel *cam,
              const std::vector<tars::render::DrawItem> *items, tars::render::Overlay *out,
              cv::Mat *frame);
    // The posted draw's result: false + *err as Renderer::draw or composite
    // says; *rendered_us (may be null): CLOCK_MONOTONIC when the draw
    // ended, before compositing.
    bool wait(std::string *err, int64_t *rendered_us = nullptr);

  private:
    EyeWorker() = default;
    void run(std::string gl, tars::render::CameraModel cam);

    enum class State { kStarting, kFailed, kIdle, kPosted, kDone, kQuit };
    std::mutex mu_;
    std::condition_variable cv_;
    State state_ = State::kStarting;
    const tars::render::CameraModel *cam_ = nullptr;
    const std::vector<tars::render::DrawItem> *items_ = nullptr;
    tars::render::Overlay *out_ = nullptr;
    cv::Mat *frame_ = nullptr;
    int64_t rendered_us_ = 0;
    bool ok_ = false;
    std::string err_;
    std::thread thread_;
};

} // namespace tars::client
