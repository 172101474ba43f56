// The window's kept picture (client/ui/frame_cache.hpp): whatever changes
// from one UI frame to the next (the video, a panel's text, a window moved
// over the video, nothing at all), the picture FrameCache leaves is, pixel
// for pixel, the one a whole redraw gives. SDL's software renderer on a
// surface, Dear ImGui with its SDL_Renderer backend: no X server needed.
#include "frame_cache.hpp"

#include <SDL.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "imgui.h"
#include "imgui_impl_sdlrenderer.h"

#include <check.h>

namespace
{

constexpr int kW = 640, kH = 400, kVidW = 320, kVidH = 240;
const SDL_Rect kVideo{20, 40, 400, 300}; // scaled, as the window shows it

struct Frame {
    int video = 0;           // the video image's number
    std::string panel = "a"; // text in the column right of the video
    std::string over = "b";  // text in a window over the video
    float over_x = 30;       // that window's x
    bool banner = false;     // a foreground warning over the video's bottom
};

struct Fixture {
    SDL_Surface *surf = nullptr;
    SDL_Renderer *r = nullptr;
    SDL_Texture *video = nullptr;

    Fixture()
    {
        ck_assert(SDL_Init(0) == 0);
        surf = SDL_CreateRGBSurfaceWithFormat(0, kW, kH, 32, SDL_PIXELFORMAT_ARGB8888);
        ck_assert_msg(surf != nullptr, "%s", SDL_GetError());
        r = SDL_CreateSoftwareRenderer(surf);
        ck_assert_msg(r != nullptr, "%s", SDL_GetError());
        video =
            SDL_CreateTexture(r, SDL_PIXELFORMAT_BGR24, SDL_TEXTUREACCESS_STREAMING, kVidW, kVidH);
        ck_assert_msg(video != nullptr, "%s", SDL_GetError());
        ImGui::CreateContext();
        ImGuiIO &io = ImGui::GetIO();
        io.DisplaySize = ImVec2(kW, kH);
        io.DeltaTime = 1.0f / 30;
        io.IniFilename = nullptr;
        ck_assert(ImGui_ImplSDLRenderer_Init(r));
    }
    ~Fixture()
    {
        ImGui_ImplSDLRenderer_Shutdown();
        ImGui::DestroyContext();
        SDL_DestroyTexture(video);
        SDL_DestroyRenderer(r);
        SDL_FreeSurface(surf);
    }

    void upload(int n)
    {
        std::vector<uint8_t> px(size_t(kVidW) * kVidH * 3);
        for (int y = 0; y < kVidH; y++)
            for (int x = 0; x < kVidW; x++)
                for (int c = 0; c < 3; c++)
                    px[(size_t(y) * kVidW + x) * 3 + c] = uint8_t(x * 3 + y * 7 + n * 40 + c * 50);
        ck_assert(SDL_UpdateTexture(video, nullptr, px.data(), kVidW * 3) == 0);
    }

    // The panels of frame f built and rendered by ImGui (not drawn yet).
    ImDrawData *build(const Frame &f)
    {
        ImGui_ImplSDLRenderer_NewFrame();
        ImGui::NewFrame();
        const ImGuiWindowFlags fl =
            ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoSavedSettings;
        ImGui::SetNextWindowPos(ImVec2(440, 0));
        ImGui::SetNextWindowSize(ImVec2(200, kH));
        ImGui::Begin("column", nullptr, fl);
        ImGui::Text("%s", f.panel.c_str());
        ImGui::Button("a button");
        ImGui::End();
        ImGui::SetNextWindowPos(ImVec2(f.over_x, 60));
        ImGui::SetNextWindowSize(ImVec2(150, 80));
        ImGui::SetNextWindowBgAlpha(0.5f); // translucent over the video
        ImGui::Begin("over the video", nullptr, fl);
        ImGui::Text("%s", f.over.c_str());
        ImGui::End();
        if (f.banner)
            ImGui::GetForegroundDrawList()->AddRectFilled(ImVec2(30, 300), ImVec2(300, 330),
                                                          IM_COL32(120, 0, 0, 200));
        ImGui::Render();
        return ImGui::GetDrawData();
    }

    std::vector<uint8_t> pixels() const
    {
        const auto *p = static_cast<const uint8_t *>(surf->pixels);
        return std::vector<uint8_t>(p, p + size_t(surf->pitch) * kH);
    }

    // What a whole redraw of the same draw data paints.
    std::vector<uint8_t> whole(ImDrawData *dd)
    {
        SDL_SetRenderDrawColor(r, 20, 20, 24, 255);
        SDL_RenderClear(r);
        SDL_RenderCopy(r, video, nullptr, &kVideo);
        ImGui_ImplSDLRenderer_RenderDrawData(dd);
        SDL_RenderFlush(r);
        return pixels();
    }
};

size_t differing(const std::vector<uint8_t> &a, const std::vector<uint8_t> &b)
{
    size_t n = 0;
    for (size_t i = 0; i < a.size(); i++)
        n += a[i] != b[i];
    return n;
}

} // namespace

// Both places the picture can be kept: the software renderer's own surface
// (as in the window under Xvfb) and a render-target texture (a GPU's way).
START_TEST(the_kept_picture_is_the_whole_redraw)
{
    Fixture fx;
    tars::ui::FrameCache cache(fx.r, _i == 0 ? tars::ui::FrameCache::Keep::kAuto
                                             : tars::ui::FrameCache::Keep::kTarget);
    // Frame by frame, what changes from the frame before (the first is drawn whole).
    std::vector<Frame> frames(12);
    for (size_t k = 1; k < frames.size(); k++) {
        Frame &f = frames[k];
        f = frames[k - 1];
        switch (k) {
        case 1:
        case 2:
        case 4:
            f.video++; // the video only
            break;
        case 3:
            f.panel = "a changed figure"; // a panel beside the video only
            break;
        case 5:
            f.over = "b changed"; // the window over the video, and the video
            f.video++;
            break;
        case 7:
            f.over_x = 200; // the window over the video moved
            break;
        case 8:
            f.banner = true; // a warning appears over the video
            f.video++;
            break;
        case 9:
            f.banner = false; // and goes
            break;
        case 10:
            f.panel = "x"; // panel and video at once
            f.video++;
            break;
        default: // 6, 11: nothing
            break;
        }
    }
    int uploaded = -1;
    for (size_t k = 0; k < frames.size(); k++) {
        const Frame &f = frames[k];
        const bool new_video = f.video != uploaded;
        if (new_video)
            fx.upload(f.video);
        uploaded = f.video;
        ImDrawData *dd = fx.build(f);
        std::string err;
        ck_assert_msg(cache.draw(dd, fx.video, kVideo, new_video, &err), "%s", err.c_str());
        SDL_RenderFlush(fx.r);
        const std::vector<uint8_t> kept = fx.pixels();
        const std::vector<uint8_t> ref = fx.whole(dd);
        if (differing(kept, ref)) {
            int x0 = kW, y0 = kH, x1 = -1, y1 = -1;
            for (int y = 0; y < kH; y++)
                for (int x = 0; x < kW; x++)
                    if (std::memcmp(&kept[size_t(y) * fx.surf->pitch + x * 4],
                                    &ref[size_t(y) * fx.surf->pitch + x * 4], 4) != 0) {
                        x0 = std::min(x0, x);
                        y0 = std::min(y0, y);
                        x1 = std::max(x1, x);
                        y1 = std::max(y1, y);
                    }
            ck_abort_msg("frame %zu: %zu bytes differ from a whole redraw, within x %d..%d, y "
                         "%d..%d",
                         k, differing(kept, ref), x0, x1, y0, y1);
        }
    }
    // Whole: the first frame, and the two where the foreground draw list
    // (the warning) came and went, a window added and removed.
    ck_assert_int_eq(cache.whole(), 3);
    ck_assert_int_eq(cache.kept(), 2); // frames 6 and 11
    ck_assert_int_eq(cache.parts(), long(frames.size()) - 5);
}
END_TEST

// The rectangles: a draw list's box is where its triangles are (a window's
// background command is clipped to the whole display), and clipping the
// draw data to a rectangle leaves nothing outside it.
START_TEST(boxes_and_clips)
{
    Fixture fx;
    Frame f;
    ImDrawData *dd = fx.build(f);
    ck_assert_int_ge(dd->CmdListsCount, 2);
    bool saw_column = false;
    for (int n = 0; n < dd->CmdListsCount; n++) {
        const SDL_Rect b = tars::ui::draw_list_box(dd, dd->CmdLists[n], kW, kH);
        // The window's own rectangle, give or take its border's fringe.
        if (b.x >= 430 && b.x <= 441) {
            saw_column = true;
            ck_assert_msg(b.w <= 211 && b.h <= kH, "box %d,%d %dx%d", b.x, b.y, b.w, b.h);
        } else {
            ck_assert_msg(b.x >= 24 && b.x <= 31 && b.w <= 160 && b.y >= 54 && b.h <= 90,
                          "box %d,%d %dx%d", b.x, b.y, b.w, b.h);
        }
    }
    ck_assert(saw_column);
    const SDL_Rect r{0, 0, 100, 100};
    tars::ui::clip_draw_data(dd, r);
    for (int n = 0; n < dd->CmdListsCount; n++)
        for (const ImDrawCmd &c : dd->CmdLists[n]->CmdBuffer)
            ck_assert(c.ClipRect.z <= c.ClipRect.x || c.ClipRect.w <= c.ClipRect.y || // empty
                      (c.ClipRect.x >= 0 && c.ClipRect.y >= 0 && c.ClipRect.z <= 100 &&
                       c.ClipRect.w <= 100));
}
END_TEST

int main()
{
    Suite *s = suite_create("frame_cache");
    TCase *tc = tcase_create("picture");
    tcase_set_timeout(tc, 60);
    tcase_add_loop_test(tc, the_kept_picture_is_the_whole_redraw, 0, 2);
    tcase_add_test(tc, boxes_and_clips);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
