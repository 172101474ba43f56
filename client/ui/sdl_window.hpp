// The SDL2 window with its renderer (SDL's software renderer works under
// Xvfb without a GPU; an accelerated one is used when there is one) and
// Dear ImGui set up on it through the SDL and SDL_Renderer backends that
// libimgui-dev ships as sources.
#pragma once

#include <SDL.h>

#include <memory>
#include <string>

namespace tars::ui
{

struct WindowOptions {
    int width = 1280, height = 800;
    bool fullscreen = false;
    int display = 0;       // the monitor for fullscreen (an HMD)
    bool software = false; // force SDL's software renderer
};

class SdlWindow
{
  public:
    // Null + *err when there is no display (the message names --headless)
    // or SDL cannot make a window or renderer.
    static std::unique_ptr<SdlWindow> create(const char *title, const WindowOptions &o,
                                             std::string *err);
    ~SdlWindow();

    SDL_Window *window() const
    {
        return win_;
    }
    SDL_Renderer *renderer() const
    {
        return ren_;
    }
    bool toggle_fullscreen(std::string *err);
    bool fullscreen() const
    {
        return fullscreen_;
    }
    const char *renderer_name() const
    {
        return renderer_name_.c_str();
    }

    void begin_frame(); // ImGui's new frame (the loop renders and presents)

  private:
    SdlWindow() = default;
    SDL_Window *win_ = nullptr;
    SDL_Renderer *ren_ = nullptr;
    bool fullscreen_ = false, imgui_ = false;
    int display_ = 0;
    std::string renderer_name_;
};

} // namespace tars::ui
