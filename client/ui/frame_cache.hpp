// The window's picture kept between UI frames (in the software renderer's
// window surface, or a render-target texture: below), so that the panels
// are drawn only when they change.
//
//   FrameCache cache(renderer);
//   ImGui::Render();
//   cache.draw(ImGui::GetDrawData(), video_tex, video_rect, new_pair, &err);
//   SDL_RenderPresent(renderer);
//
// Through SDL's software renderer (Xvfb, a PC without a GPU) every ImGui
// triangle is rasterized on the CPU: drawing the panels took 7-8 ms of a
// UI frame, more than the rest of it once the arm rests (docs/performance.md).
// Most frames change only the video, and a few panels' figures. draw()
// compares ImGui's output, window by window (each ImDrawList: every vertex,
// index and command, exactly), with the one drawn last, and repaints only
// the rectangles that changed: a changed window's area (as drawn before and
// now) and, with a new image or a changed window over it, the video's (last:
// SDL samples a scaled copy differently when it is clipped, so the video is
// always copied whole). A rectangle is repainted as a
// whole picture would paint it (background, video, then every panel's
// triangles, clipped to it), so the kept picture is always the one a whole
// redraw would give. A new window size, the video moved, windows added or
// removed, or more than kMaxRects rectangles: the whole picture.
// Where the picture is kept: SDL's software renderer draws into the
// window's surface, which keeps its pixels from one present to the next
// (a new surface, after a resize, is drawn whole): the picture is kept
// there and nothing is copied (Keep::kOutput). Other renderers (a GPU's)
// may discard the back buffer at each present: the picture is kept in a
// render-target texture and copied to the window every frame
// (Keep::kTarget); without render targets every frame is drawn whole.
#pragma once

#include <SDL.h>

#include <cstdint>
#include <string>
#include <vector>

#include "imgui.h"

namespace tars::ui
{

class FrameCache
{
  public:
    enum class Keep { kAuto, kOutput, kTarget };
    explicit FrameCache(SDL_Renderer *r, Keep keep = Keep::kAuto);
    ~FrameCache();
    FrameCache(const FrameCache &) = delete;
    FrameCache &operator=(const FrameCache &) = delete;

    // Draws the window's picture into the renderer's output (not presented).
    // video may be null (no pair yet). dd's clip rectangles may be changed.
    // False + *err on an SDL failure (the frame is then drawn whole, directly).
    bool draw(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &video_rect, bool video_changed,
              std::string *err);
    // The kept picture is lost (SDL_RENDER_TARGETS_RESET): the next draw is whole.
    void invalidate()
    {
        valid_ = false;
    }
    long whole() const
    {
        return whole_;
    }
    long parts() const
    {
        return parts_;
    }
    long kept() const
    {
        return kept_;
    }
    static constexpr size_t kMaxRects = 6;

  private:
    void draw_whole(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &vr);
    // Repaints r of the kept picture as draw_whole would.
    void draw_rect(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &vr, const SDL_Rect &r);
    bool ensure_target(int w, int h, std::string *err);

    SDL_Renderer *r_;
    Keep keep_ = Keep::kTarget;
    SDL_Texture *target_ = nullptr;
    int tw_ = 0, th_ = 0;
    bool valid_ = false;
    SDL_Rect vr_{0, 0, 0, 0};
    // ImGui's output as drawn last and now: per draw list, its bytes and
    // the pixels it may touch.
    std::vector<std::vector<uint8_t>> drawn_, now_;
    std::vector<SDL_Rect> drawn_box_, now_box_;
    std::vector<ImVec4> clips_; // the draw data's own clip rectangles, between passes
    long whole_ = 0, parts_ = 0, kept_ = 0;
};

// One ImGui draw list as bytes (vertices, indices, commands): equal bytes
// draw equal pixels.
void serialize_draw_list(const ImDrawList *l, std::vector<uint8_t> *out);
// The framebuffer pixels a draw list may touch: the union of its commands'
// clip rectangles and the extent of its vertices, intersected, rounded
// outwards, within w x h (empty: none).
SDL_Rect draw_list_box(const ImDrawData *dd, const ImDrawList *l, int w, int h);
// Every command's clip rectangle intersected with r (framebuffer pixels);
// a command left with nothing to draw gets an empty one.
void clip_draw_data(ImDrawData *dd, const SDL_Rect &r);

} // namespace tars::ui
