// One eye's overlay rendered on a thread of its own, so that both eyes of a
// stereo pair render at once on a 2-core machine (StereoOverlay draws the
// left eye on the calling thread meanwhile). The thread owns its GL context
// and Renderer from start to end: every GL call for this eye is made on it.
//
//   auto w = EyeWorker::start("osmesa", right_cam, &err);   // null + err
//   w->post(&right_cam, &items, &overlay_right);            // returns at once
//   ... draw the left eye ...
//   if (!w->wait(&err)) ...                                 // the right is done
//
// post() and wait() alternate, from one thread; what post() points at must
// stay unchanged until wait() returns.
#pragma once

#include <condition_variable>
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

    void post(const tars::render::CameraModel *cam,
              const std::vector<tars::render::DrawItem> *items, tars::render::Overlay *out);
    // The posted draw's result: false + *err as Renderer::draw says.
    bool wait(std::string *err);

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
    bool ok_ = false;
    std::string err_;
    std::thread thread_;
};

} // namespace tars::client
