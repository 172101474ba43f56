#include "window_loop.hpp"
#include "tars_time.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>

#include "imgui.h"
#include "imgui_impl_sdl.h"
#include "imgui_impl_sdlrenderer.h"
#include "panels.hpp"
#include "sdl_keys.hpp"
#include "frame_cache.hpp"
#include "panel_layout.hpp"
#include "sdl_window.hpp"
#include "texture_sink.hpp"
#include "view_mode.hpp"

namespace tars::ui
{
namespace
{

std::atomic<bool> g_quit{false};
void on_signal(int)
{
    g_quit = true;
}

// With no new pair and no input, the screen is redrawn at most this often
// (the HUD's ages and the messages' fading): LCM's joint states arrive at
// >= 100 Hz, and a software redraw per message would cost a core.
constexpr int64_t kIdleRedrawUs = 33000;

// The video fitted into the area left of the panel column, aspect kept.
SDL_Rect video_rect(int tex_w, int tex_h, float x0, float y0, float w, float h)
{
    SDL_Rect r{static_cast<int>(x0), static_cast<int>(y0), 0, 0};
    if (tex_w <= 0 || tex_h <= 0 || w <= 0 || h <= 0)
        return r;
    const float s = std::min(w / tex_w, h / tex_h);
    r.w = static_cast<int>(tex_w * s);
    r.h = static_cast<int>(tex_h * s);
    r.x = static_cast<int>(x0 + (w - r.w) / 2);
    r.y = static_cast<int>(y0 + (h - r.h) / 2);
    return r;
}

} // namespace

int run_window(const char *prog, const tars::client::Options &o, lcm::LCM &lcm,
               tars::client::LcmInput &in, tars::client::FramePipeline &pipeline,
               tars::client::OperatorSession &session)
{
    std::string err;
    WindowOptions wo;
    wo.fullscreen = o.fullscreen;
    wo.display = o.display;
    auto win = SdlWindow::create("TARS operator", wo, &err);
    if (!win) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 2;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    TextureSink sink(win->renderer());
    FrameCache cache(win->renderer());
    HeldNumber shown_age(250000); // the HUD bar's data age, 4 times a second
    bool cache_failed = false;
    View view = View::kLeftEye;
    auto show = [&](View v) { // what the pipeline draws and the sink uploads
        pipeline.set_layout(view_layout(v));
        pipeline.set_eyes(view_eyes(v));
        sink.set_eye(v == View::kRightEye ? 1 : 0);
    };
    show(view);
    std::fprintf(stderr, "%s: window open (%s renderer); waiting for TARS_STEREO on %s\n", prog,
                 win->renderer_name(), o.lcm_url.empty() ? "LCM's default URL" : o.lcm_url.c_str());
    // One UI frame, and its parts: the pipeline (decode to upload), the
    // panels built (ImGui), the picture drawn (FrameCache) and presented.
    tars::client::LatencyStats ui_frame, st_pipeline, st_build, st_draw, st_present;
    int64_t last_frame = tars_mono_us(), fps_t0 = last_frame, last_report = last_frame;
    long frames = 0, fps_frames = 0;
    double fps = 0;
    int rc = 0;
    bool quit = false;
    SDL_Rect shown{0, 0, 0, 0};
    DepthUi depth_ui;
    SDL_Rect last_vr{0, 0, 0, 0};
    while (!quit && !g_quit && !session.done()) {
        // Up to ~8 ms for LCM: the UI runs at >= 60 Hz, video at camera rate.
        if (auto *stamps = pipeline.stamps())
            stamps->tick();
        if (!in.drain(lcm, 8)) {
            if (g_quit)
                break; // SIGTERM/SIGINT interrupted the wait: an orderly exit
            std::fprintf(stderr, "%s: LCM receive failed\n", prog);
            rc = 1;
            break;
        }
        const int64_t t_frame0 = tars_mono_us();
        SDL_Event ev;
        bool input = false;
        while (SDL_PollEvent(&ev)) {
            input = true;
            ImGui_ImplSDL2_ProcessEvent(&ev);
            if (ev.type == SDL_RENDER_TARGETS_RESET || ev.type == SDL_RENDER_DEVICE_RESET)
                cache.invalidate();
            if (ev.type == SDL_QUIT ||
                (ev.type == SDL_WINDOWEVENT && ev.window.event == SDL_WINDOWEVENT_CLOSE))
                quit = true;
            // The 3D pointer: a click on a one-eye view's video points that pixel.
            if (depth_ui.pointing && ev.type == SDL_MOUSEBUTTONDOWN &&
                ev.button.button == SDL_BUTTON_LEFT && !ImGui::GetIO().WantCaptureMouse &&
                last_vr.w > 0 && last_vr.h > 0 && ev.button.x >= last_vr.x &&
                ev.button.y >= last_vr.y && ev.button.x < last_vr.x + last_vr.w &&
                ev.button.y < last_vr.y + last_vr.h) {
                if (view != View::kLeftEye && view != View::kRightEye) {
                    depth_ui.message = "point in the left-eye or right-eye view (V)";
                } else {
                    const cv::Point2d px(
                        (ev.button.x - last_vr.x + 0.5) * sink.width() / last_vr.w - 0.5,
                        (ev.button.y - last_vr.y + 0.5) * sink.height() / last_vr.h - 0.5);
                    std::string why;
                    if (!pipeline.point_click(view == View::kRightEye ? 1 : 0, px, &why))
                        depth_ui.message = why;
                    else
                        depth_ui.message.clear();
                }
                continue;
            }
            tars::op::Event e;
            if (!event_from_sdl(ev, t_frame0, &e))
                continue;
            // Typing into a panel's field is not a jog, but STOP is always STOP.
            if (ImGui::GetIO().WantTextInput && e.key != tars::op::Key::kEscape)
                continue;
            session.push(e);
        }
        if (!session.before_pair(in, pipeline)) {
            rc = 1;
            break;
        }
        for (tars::op::Command c : session.take_window_commands()) {
            input = true;
            if (c == tars::op::Command::kCycleView) {
                view = next_view(view);
                show(view);
                std::fprintf(stderr, "%s: view %s\n", prog, view_name(view));
            } else if (c == tars::op::Command::kFullscreen && !win->toggle_fullscreen(&err)) {
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            }
        }
        bool uploaded = false;
        const int64_t t_pipe0 = tars_mono_us();
        if (in.latest) {
            tars::client::log_bad_datagrams(prog, in);
            pipeline.set_input_health(in.bad_since_good, in.bad_frames());
            pipeline.set_received_us(tars::latency::wall_to_mono_us(in.latest_recv_utime));
            auto out = pipeline.process(std::move(in.latest),
                                        in.have_joints ? &in.last_joints : nullptr, sink, &err);
            if (out == tars::client::PairOutcome::kFatal) {
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
                rc = 1;
                break;
            }
            if (out == tars::client::PairOutcome::kDropped && pipeline.dropped() <= 5)
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            uploaded = out == tars::client::PairOutcome::kConsumed;
            if (uploaded && sink.uploads() == 1)
                std::fprintf(stderr, "%s: first pair shown (pair %lld)\n", prog,
                             static_cast<long long>(sink.pair_id()));
        }
        // Nothing new to show: wait for LCM again (STOP and every other key
        // are handled above, whether or not this frame is drawn).
        if (!uploaded && !input && t_frame0 - last_frame < kIdleRedrawUs)
            continue;
        const int64_t t_build0 = tars_mono_us();
        if (uploaded)
            st_pipeline.add((t_build0 - t_pipe0) / 1000.0);
        // Draw: video, then the panels over it.
        int ww = 0, wh = 0;
        SDL_GetRendererOutputSize(win->renderer(), &ww, &wh);
        win->begin_frame();
        FrameInfo fi;
        fi.video_age_ms =
            shown_age.update(session.view().video_age_ms, session.view().video_stale, t_frame0);
        fi.view = view_name(view);
        fi.renderer = win->renderer_name();
        fi.ui_fps = fps;
        fi.pair_id = sink.pair_id();
        fi.fullscreen = win->fullscreen();
        const int64_t now = tars_mono_us();
        SDL_Rect vr;
        float bar = 0;
        if (win->fullscreen()) {
            // An HMD's (or a wall's) screen: the video alone, as large as
            // its aspect allows, centred; the margins only letterbox it.
            vr = video_rect(sink.width(), sink.height(), 0, 0, static_cast<float>(ww),
                            static_cast<float>(wh));
            draw_fullscreen_overlay(session, static_cast<float>(ww), static_cast<float>(wh), now);
        } else {
            bar = draw_hud_bar(session, fi, now);
            const PanelLayout pl =
                panel_layout(static_cast<float>(ww), static_cast<float>(wh), bar);
            draw_plan_panel(session, pl.plan.x, pl.plan.y, pl.plan.w, pl.plan.h, now);
            draw_messages(session, pl.messages.x, pl.messages.y, pl.messages.w, now, kMessageLines);
            vr = video_rect(sink.width(), sink.height(), pl.video.x, pl.video.y, pl.video.w,
                            pl.video.h);
            draw_depth_panel(depth_ui, pipeline, session, pl.depth_x, pl.depth_bottom, now);
        }
        last_vr = vr;
        if (vr.w != shown.w || vr.h != shown.h || vr.x != shown.x || vr.y != shown.y) {
            // Said once per change: where the video went (tests and the
            // operator's log read it; the screenshots show it).
            shown = vr;
            if (vr.w > 0)
                std::fprintf(stderr, "%s: video %dx%d at %d,%d in a %dx%d %s on display %d%s%s\n",
                             prog, vr.w, vr.h, vr.x, vr.y, ww, wh,
                             win->fullscreen() ? "fullscreen window" : "window", win->display(),
                             win->x_screen().empty() ? "" : ", X screen ", win->x_screen().c_str());
        }
        if (session.view().video_stale) {
            ImDrawList *dl = ImGui::GetForegroundDrawList();
            const char *msg = std::isfinite(session.view().video_age_ms)
                                  ? "VIDEO STALE: no fresh TARS_STEREO"
                                  : "NO VIDEO: waiting for TARS_STEREO";
            // At the video's bottom edge: the burned-in HUD is at its top.
            const float y = vr.h > 0 ? vr.y + vr.h - 44.0f : bar + 10.0f;
            dl->AddRectFilled(ImVec2(vr.x + 10.0f, y), ImVec2(vr.x + 420.0f, y + 34),
                              IM_COL32(120, 0, 0, 200));
            dl->AddText(nullptr, 22, ImVec2(vr.x + 18.0f, y + 4), IM_COL32(255, 255, 255, 255),
                        msg);
        }
        ImGui::Render();
        const int64_t t_draw0 = tars_mono_us();
        if (!cache.draw(ImGui::GetDrawData(), sink.texture(), vr, uploaded, &err) &&
            !cache_failed) {
            cache_failed = true; // drawn whole instead; said once
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        }
        const int64_t t_present0 = tars_mono_us();
        SDL_RenderPresent(win->renderer());
        const int64_t t_end = tars_mono_us();
        st_build.add((t_draw0 - t_build0) / 1000.0);
        st_draw.add((t_present0 - t_draw0) / 1000.0);
        st_present.add((t_end - t_present0) / 1000.0);
        if (uploaded)
            sink.presented(t_end);
        // tars-latency's last stage: the pair is on the screen.
        if (uploaded && pipeline.stamps()) {
            pipeline.stamps()->displayed(t_end);
            pipeline.stamps()->publish();
        }
        ui_frame.add((t_end - t_frame0) / 1000.0);
        frames++;
        fps_frames++;
        if (t_end - fps_t0 >= 1000000) {
            fps = fps_frames * 1e6 / (t_end - fps_t0);
            fps_frames = 0;
            fps_t0 = t_end;
        }
        if (t_end - last_report >= 5000000) {
            last_report = t_end;
            std::fprintf(stderr,
                         "%s: ui %.0f fps, frame p99 %.1f ms; %ld pairs shown, "
                         "capture->presented p99 %.1f ms\n",
                         prog, fps, ui_frame.quantile_ms(0.99), sink.uploads(),
                         sink.capture_to_presented().quantile_ms(0.99));
        }
        last_frame = t_end;
    }
    std::fprintf(stderr,
                 "%s: window closed: %ld ui frames (p50 %.2f ms, p99 %.2f ms); received "
                 "%ld pairs, shown %ld; capture->presented p50 %.1f ms, p99 %.1f ms\n",
                 prog, frames, ui_frame.quantile_ms(0.5), ui_frame.quantile_ms(0.99), in.received,
                 sink.uploads(), sink.capture_to_presented().quantile_ms(0.5),
                 sink.capture_to_presented().quantile_ms(0.99));
    std::fprintf(stderr,
                 "%s: ui frame p50 parts: pipeline %.1f ms (frames with a new pair), panels "
                 "built %.1f ms, picture drawn %.1f ms, presented %.1f ms; pictures drawn whole "
                 "%ld, in parts %ld, kept %ld; overlays reused %ld of %ld\n",
                 prog, st_pipeline.quantile_ms(0.5), st_build.quantile_ms(0.5),
                 st_draw.quantile_ms(0.5), st_present.quantile_ms(0.5), cache.whole(),
                 cache.parts(), cache.kept(), pipeline.overlays_reused(), pipeline.rendered());
    if (in.bad_master || in.bad_status)
        std::fprintf(stderr,
                     "%s: skipped %ld TARS_MASTER_ARM and %ld TARS_STATUS datagrams that did not "
                     "decode (the last: %s)\n",
                     prog, in.bad_master, in.bad_status, in.last_other_error.c_str());
    return rc;
}

} // namespace tars::ui
