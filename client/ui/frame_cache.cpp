#include "frame_cache.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "imgui.h"
#include "imgui_impl_sdlrenderer.h"
#include "texture_sink.hpp"

namespace tars::ui
{
namespace
{

template <typename T> void put(std::vector<uint8_t> *out, const T &v)
{
    const auto *p = reinterpret_cast<const uint8_t *>(&v);
    out->insert(out->end(), p, p + sizeof v);
}

void put_bytes(std::vector<uint8_t> *out, const void *data, size_t n)
{
    const auto *p = static_cast<const uint8_t *>(data);
    out->insert(out->end(), p, p + n);
}

} // namespace

void serialize_draw_list(const ImDrawList *l, std::vector<uint8_t> *out)
{
    out->clear();
    put(out, l->VtxBuffer.Size);
    put_bytes(out, l->VtxBuffer.Data, sizeof(ImDrawVert) * size_t(l->VtxBuffer.Size));
    put(out, l->IdxBuffer.Size);
    put_bytes(out, l->IdxBuffer.Data, sizeof(ImDrawIdx) * size_t(l->IdxBuffer.Size));
    put(out, l->CmdBuffer.Size);
    for (const ImDrawCmd &c : l->CmdBuffer) {
        put(out, c.ClipRect);
        put(out, c.TextureId);
        put(out, c.VtxOffset);
        put(out, c.IdxOffset);
        put(out, c.ElemCount);
        put(out, c.UserCallback);
    }
}

namespace
{

// The draw data's display coordinates -> framebuffer pixels, as the backend maps them.
struct ToPixels {
    float ox, oy, sx, sy;
    explicit ToPixels(const ImDrawData *dd)
        : ox(dd->DisplayPos.x), oy(dd->DisplayPos.y),
          sx(dd->FramebufferScale.x > 0 ? dd->FramebufferScale.x : 1.0f),
          sy(dd->FramebufferScale.y > 0 ? dd->FramebufferScale.y : 1.0f)
    {
    }
};

} // namespace

SDL_Rect draw_list_box(const ImDrawData *dd, const ImDrawList *l, int w, int h)
{
    const ToPixels m(dd);
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (const ImDrawCmd &c : l->CmdBuffer) {
        if (c.ElemCount == 0)
            continue;
        x0 = std::min(x0, (c.ClipRect.x - m.ox) * m.sx);
        y0 = std::min(y0, (c.ClipRect.y - m.oy) * m.sy);
        x1 = std::max(x1, (c.ClipRect.z - m.ox) * m.sx);
        y1 = std::max(y1, (c.ClipRect.w - m.oy) * m.sy);
    }
    // A window's first command (its background) is clipped to the whole
    // display: the triangles' own extent bounds it better.
    float vx0 = 1e30f, vy0 = 1e30f, vx1 = -1e30f, vy1 = -1e30f;
    for (const ImDrawVert &v : l->VtxBuffer) {
        vx0 = std::min(vx0, v.pos.x);
        vy0 = std::min(vy0, v.pos.y);
        vx1 = std::max(vx1, v.pos.x);
        vy1 = std::max(vy1, v.pos.y);
    }
    x0 = std::max(x0, (vx0 - m.ox) * m.sx - 1);
    y0 = std::max(y0, (vy0 - m.oy) * m.sy - 1);
    x1 = std::min(x1, (vx1 - m.ox) * m.sx + 1);
    y1 = std::min(y1, (vy1 - m.oy) * m.sy + 1);
    const int ix0 = std::max(0, int(std::floor(x0))), iy0 = std::max(0, int(std::floor(y0)));
    const int ix1 = std::min(w, int(std::ceil(x1))), iy1 = std::min(h, int(std::ceil(y1)));
    if (ix1 <= ix0 || iy1 <= iy0)
        return SDL_Rect{0, 0, 0, 0};
    return SDL_Rect{ix0, iy0, ix1 - ix0, iy1 - iy0};
}

void clip_draw_data(ImDrawData *dd, const SDL_Rect &r)
{
    const ToPixels m(dd);
    const float x0 = m.ox + r.x / m.sx, y0 = m.oy + r.y / m.sy;
    const float x1 = x0 + r.w / m.sx, y1 = y0 + r.h / m.sy;
    for (int n = 0; n < dd->CmdListsCount; n++) {
        for (ImDrawCmd &c : dd->CmdLists[n]->CmdBuffer) {
            ImVec4 &k = c.ClipRect;
            k.x = std::max(k.x, x0);
            k.y = std::max(k.y, y0);
            k.z = std::min(k.z, x1);
            k.w = std::min(k.w, y1);
            if (k.z < k.x)
                k.z = k.x; // nothing left: the backend skips an empty rectangle
            if (k.w < k.y)
                k.w = k.y;
        }
    }
}

FrameCache::FrameCache(SDL_Renderer *r, Keep keep) : r_(r)
{
    SDL_RendererInfo info;
    if (keep == Keep::kAuto && SDL_GetRendererInfo(r, &info) == 0 &&
        (info.flags & SDL_RENDERER_SOFTWARE))
        keep = Keep::kOutput;
    keep_ = keep == Keep::kOutput ? Keep::kOutput : Keep::kTarget;
}

FrameCache::~FrameCache()
{
    if (target_)
        SDL_DestroyTexture(target_);
}

bool FrameCache::ensure_target(int w, int h, std::string *err)
{
    if (target_ && tw_ == w && th_ == h)
        return true;
    if (target_)
        SDL_DestroyTexture(target_);
    valid_ = false;
    // The window's own format: the kept picture is then copied to it as it is.
    Uint32 f = window_pixel_format(r_);
    if (f == SDL_PIXELFORMAT_BGR24) // not a 32-bit format of its own
        f = SDL_PIXELFORMAT_ARGB8888;
    target_ = SDL_CreateTexture(r_, f, SDL_TEXTUREACCESS_TARGET, w, h);
    if (!target_) {
        *err = std::string("window: the kept picture: SDL_CreateTexture: ") + SDL_GetError();
        return false;
    }
    SDL_SetTextureBlendMode(target_, SDL_BLENDMODE_NONE);
    tw_ = w;
    th_ = h;
    return true;
}

void FrameCache::draw_whole(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &vr)
{
    SDL_SetRenderDrawColor(r_, 20, 20, 24, 255);
    SDL_RenderClear(r_);
    if (video)
        SDL_RenderCopy(r_, video, nullptr, &vr);
    ImGui_ImplSDLRenderer_RenderDrawData(dd);
}

void FrameCache::draw_rect(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &vr,
                           const SDL_Rect &r)
{
    SDL_RenderSetClipRect(r_, &r);
    SDL_Rect under;
    const bool covered = video && SDL_IntersectRect(&r, &vr, &under) &&
                         std::memcmp(&under, &r, sizeof r) == 0; // the opaque video covers r
    if (!covered) {
        SDL_SetRenderDrawBlendMode(r_, SDL_BLENDMODE_NONE);
        SDL_SetRenderDrawColor(r_, 20, 20, 24, 255);
        SDL_RenderFillRect(r_, &r);
    }
    if (video)
        SDL_RenderCopy(r_, video, nullptr, &vr);
    // The backend sets each command's clip rectangle itself: clipped to r
    // here, then put back for the next rectangle.
    clips_.clear();
    for (int n = 0; n < dd->CmdListsCount; n++)
        for (const ImDrawCmd &c : dd->CmdLists[n]->CmdBuffer)
            clips_.push_back(c.ClipRect);
    clip_draw_data(dd, r);
    ImGui_ImplSDLRenderer_RenderDrawData(dd);
    size_t k = 0;
    for (int n = 0; n < dd->CmdListsCount; n++)
        for (ImDrawCmd &c : dd->CmdLists[n]->CmdBuffer)
            c.ClipRect = clips_[k++];
    SDL_RenderSetClipRect(r_, nullptr);
}

bool FrameCache::draw(ImDrawData *dd, SDL_Texture *video, const SDL_Rect &vr, bool video_changed,
                      std::string *err)
{
    int w = 0, h = 0;
    SDL_GetRendererOutputSize(r_, &w, &h);
    if (w <= 0 || h <= 0)
        return true; // minimized: nothing to draw into
    if (!SDL_RenderTargetSupported(r_)) {
        draw_whole(dd, video, vr);
        whole_++;
        return true;
    }
    const bool direct = keep_ == Keep::kOutput;
    if (direct && (w != tw_ || h != th_)) {
        valid_ = false; // a new window surface: its pixels are not ours yet
        tw_ = w;
        th_ = h;
    }
    if (!direct && (!ensure_target(w, h, err) || SDL_SetRenderTarget(r_, target_) != 0)) {
        if (err->empty())
            *err = std::string("window: SDL_SetRenderTarget: ") + SDL_GetError();
        SDL_SetRenderTarget(r_, nullptr);
        draw_whole(dd, video, vr);
        whole_++;
        return false;
    }
    const size_t n = size_t(std::max(dd->CmdListsCount, 0));
    now_.resize(n);
    now_box_.resize(n);
    for (size_t i = 0; i < n; i++) {
        serialize_draw_list(dd->CmdLists[i], &now_[i]);
        now_box_[i] = draw_list_box(dd, dd->CmdLists[i], w, h);
    }
    bool whole = !valid_ || n != drawn_.size() || std::memcmp(&vr, &vr_, sizeof vr) != 0;
    std::vector<SDL_Rect> rects;
    auto add = [&](const SDL_Rect &r) {
        if (!SDL_RectEmpty(&r))
            rects.push_back(r);
    };
    for (size_t i = 0; !whole && i < n; i++) {
        if (now_[i] == drawn_[i])
            continue;
        add(drawn_box_[i]);
        add(now_box_[i]);
    }
    // SDL scales the video afresh for each clip rectangle, and a clipped
    // scaled copy samples the image a pixel differently: a rectangle over
    // the video repaints the video's whole rectangle too, last.
    bool video_too = video_changed && video;
    for (const SDL_Rect &r : rects)
        video_too = video_too || (video && SDL_HasIntersection(&r, &vr));
    if (video_too)
        add(vr);
    whole = whole || rects.size() > kMaxRects;
    if (whole) {
        draw_whole(dd, video, vr);
        vr_ = vr;
        valid_ = true;
        whole_++;
    } else if (!rects.empty()) {
        for (const SDL_Rect &r : rects)
            draw_rect(dd, video, vr, r);
        parts_++;
    } else {
        kept_++;
    }
    drawn_.swap(now_);
    drawn_box_.swap(now_box_);
    if (!direct) {
        SDL_SetRenderTarget(r_, nullptr);
        SDL_RenderCopy(r_, target_, nullptr, nullptr);
    }
    return true;
}

} // namespace tars::ui
