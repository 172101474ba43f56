#include "sdl_window.hpp"

#include <cstdlib>
#include <string>

#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "imgui_impl_sdlrenderer.h"

namespace tars::ui
{
namespace
{

// SDL's displays are separate X screens when there are several and all
// start at 0,0 (monitors of one screen have distinct origins).
bool separate_x_screens(int displays)
{
    const char *driver = SDL_GetCurrentVideoDriver();
    if (!driver || std::string(driver) != "x11" || displays < 2)
        return false;
    for (int d = 0; d < displays; d++) {
        SDL_Rect r;
        if (SDL_GetDisplayBounds(d, &r) != 0 || r.x != 0 || r.y != 0)
            return false;
    }
    return true;
}

} // namespace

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
    auto software_hints = [soft] {
        if (!soft)
            return;
        // Also no GL-backed window framebuffer: SDL would otherwise probe
        // GLX for one, on the thread whose current context is OSMesa's.
        SDL_SetHint(SDL_HINT_RENDER_DRIVER, "software");
        SDL_SetHint(SDL_HINT_FRAMEBUFFER_ACCELERATION, "0");
    };
    software_hints();
    std::unique_ptr<SdlWindow> w(new SdlWindow());
    const int displays = SDL_GetNumVideoDisplays();
    if (o.fullscreen && (o.display < 0 || o.display >= displays)) {
        *err = "--display " + std::to_string(o.display) + ": there are " +
               std::to_string(displays) + " displays (0.." + std::to_string(displays - 1) + ")";
        return nullptr;
    }
    int sdl_display = o.display;
    if (o.display > 0 && separate_x_screens(displays)) {
        // Separate X screens (an HMD as its own screen; Xvfb -screen 0 ...
        // -screen 1 ...): SDL lists one display per screen, all at 0,0,
        // then picks a window's screen by its position, so always the
        // first. The screen is chosen when X is opened instead: DISPLAY
        // :N.S and SDL's plain Xlib displays (no XRandR), whose one
        // display is that default screen.
        const std::string dpy = display ? display : "";
        const size_t colon = dpy.rfind(':');
        if (colon == std::string::npos) {
            *err = "--display " + std::to_string(o.display) + ": DISPLAY '" + dpy +
                   "' names no X display";
            return nullptr;
        }
        const size_t dot = dpy.find('.', colon);
        const std::string screen = dpy.substr(0, dot == std::string::npos ? dpy.size() : dot) +
                                   "." + std::to_string(o.display);
        SDL_Quit(); // clears every hint: set again below
        setenv("DISPLAY", screen.c_str(), 1);
        SDL_SetHint(SDL_HINT_VIDEO_X11_XRANDR, "0");
        software_hints();
        if (SDL_Init(SDL_INIT_VIDEO | SDL_INIT_TIMER) != 0) {
            *err = "--display " + std::to_string(o.display) + ": X screen " + screen +
                   ": SDL_Init: " + SDL_GetError();
            return nullptr;
        }
        w->x_screen_ = screen;
        sdl_display = 0;
    }
    w->display_ = o.display;
    w->sdl_display_ = sdl_display;
    w->windowed_w_ = o.width;
    w->windowed_h_ = o.height;
    Uint32 flags = SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI;
    int x = SDL_WINDOWPOS_CENTERED_DISPLAY(sdl_display), y = x, width = o.width, height = o.height;
    SDL_Rect b;
    if (o.fullscreen && SDL_GetDisplayBounds(sdl_display, &b) == 0) {
        // Made the display's size and place from the start: without a
        // window manager (Xvfb, a bare HMD screen) nobody resizes a window
        // for _NET_WM_STATE_FULLSCREEN, and SDL, believing it fullscreen,
        // drew a display-sized frame into the smaller window: the video
        // off-centre, a black margin at the left and top.
        flags |= SDL_WINDOW_FULLSCREEN_DESKTOP | SDL_WINDOW_BORDERLESS;
        x = b.x;
        y = b.y;
        width = b.w;
        height = b.h;
    } else if (o.fullscreen) {
        flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
    }
    w->win_ = SDL_CreateWindow(title, x, y, width, height, flags);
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
    SDL_Rect b;
    int d = SDL_GetWindowDisplayIndex(win_);
    if (d < 0)
        d = sdl_display_;
    if (on && SDL_GetDisplayBounds(d, &b) == 0) {
        // The display's size first, as at creation (no window manager
        // would resize it).
        SDL_SetWindowBordered(win_, SDL_FALSE);
        SDL_SetWindowPosition(win_, b.x, b.y);
        SDL_SetWindowSize(win_, b.w, b.h);
    }
    if (SDL_SetWindowFullscreen(win_, on ? SDL_WINDOW_FULLSCREEN_DESKTOP : 0) != 0) {
        *err = std::string("fullscreen: ") + SDL_GetError();
        return false;
    }
    if (!on) {
        SDL_SetWindowBordered(win_, SDL_TRUE);
        SDL_SetWindowSize(win_, windowed_w_, windowed_h_);
        SDL_SetWindowPosition(win_, SDL_WINDOWPOS_CENTERED_DISPLAY(d),
                              SDL_WINDOWPOS_CENTERED_DISPLAY(d));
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
