#include "sdl_window.hpp"

#include <cstdlib>

#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "imgui_impl_sdlrenderer.h"

namespace tars::ui
{

std::unique_ptr<SdlWindow> SdlWindow::create(const char *title, const WindowOptions &o,
                                             std::string *err)
{
    const char *display = std::getenv("DISPLAY");
    const char *wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland) && !std::getenv("SDL_VIDEODRIVER")) {
        *err = "no display: DISPLAY is not set (run under X11 or Xvfb, or use --headless to "
               "write PNG pairs instead of opening the window)";
        return nullptr;
    }
    if (SDL_Init(SDL_INIT_VIDEO | SDL_INIT_TIMER) != 0) {
        *err = std::string("no display: SDL_Init: ") + SDL_GetError() +
               " (use --headless to run without a window)";
        return nullptr;
    }
    // SDL's software renderer unless SDL_RENDER_DRIVER asks for another:
    // an OpenGL renderer would share the thread's current-context state
    // with the overlay's OSMesa/EGL context, and one frame upload per pair
    // plus the panels is cheap in software (docs/operator.md, benchmarks).
    const char *driver = std::getenv("SDL_RENDER_DRIVER");
    const bool soft = o.software || !driver || !*driver || std::string(driver) == "software";
    if (soft) {
        // Also no GL-backed window framebuffer: SDL would otherwise probe
        // GLX for one, on the thread whose current context is OSMesa's.
        SDL_SetHint(SDL_HINT_RENDER_DRIVER, "software");
        SDL_SetHint(SDL_HINT_FRAMEBUFFER_ACCELERATION, "0");
    }
    std::unique_ptr<SdlWindow> w(new SdlWindow());
    const int displays = SDL_GetNumVideoDisplays();
    if (o.fullscreen && (o.display < 0 || o.display >= displays)) {
        *err = "--display " + std::to_string(o.display) + ": there are " +
               std::to_string(displays) + " displays (0.." + std::to_string(displays - 1) + ")";
        return nullptr;
    }
    w->display_ = o.display;
    Uint32 flags = SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI;
    if (o.fullscreen)
        flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
    w->win_ = SDL_CreateWindow(title, SDL_WINDOWPOS_CENTERED_DISPLAY(o.display),
                               SDL_WINDOWPOS_CENTERED_DISPLAY(o.display), o.width, o.height, flags);
    if (!w->win_) {
        *err = std::string("SDL_CreateWindow: ") + SDL_GetError();
        return nullptr;
    }
    w->fullscreen_ = o.fullscreen;
    w->ren_ = SDL_CreateRenderer(w->win_, -1, soft ? SDL_RENDERER_SOFTWARE : 0);
    if (!w->ren_ && !soft)
        w->ren_ = SDL_CreateRenderer(w->win_, -1, SDL_RENDERER_SOFTWARE);
    if (!w->ren_) {
        *err = std::string("SDL_CreateRenderer: ") + SDL_GetError();
        return nullptr;
    }
    SDL_RendererInfo info;
    if (SDL_GetRendererInfo(w->ren_, &info) == 0)
        w->renderer_name_ = info.name;
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr; // the layout is ours, not a file's
    ImGui::StyleColorsDark();
    ImGui_ImplSDL2_InitForSDLRenderer(w->win_);
    ImGui_ImplSDLRenderer_Init(w->ren_);
    w->imgui_ = true;
    return w;
}

SdlWindow::~SdlWindow()
{
    if (imgui_) {
        ImGui_ImplSDLRenderer_Shutdown();
        ImGui_ImplSDL2_Shutdown();
        ImGui::DestroyContext();
    }
    if (ren_)
        SDL_DestroyRenderer(ren_);
    if (win_)
        SDL_DestroyWindow(win_);
    SDL_Quit();
}

bool SdlWindow::toggle_fullscreen(std::string *err)
{
    const bool on = !fullscreen_;
    if (SDL_SetWindowFullscreen(win_, on ? SDL_WINDOW_FULLSCREEN_DESKTOP : 0) != 0) {
        *err = std::string("fullscreen: ") + SDL_GetError();
        return false;
    }
    fullscreen_ = on;
    return true;
}

void SdlWindow::begin_frame()
{
    ImGui_ImplSDLRenderer_NewFrame();
    ImGui_ImplSDL2_NewFrame();
    ImGui::NewFrame();
}

} // namespace tars::ui
