#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "imgui.h"
#include "panels.hpp"
#include "operator/phantom_jog.hpp"

namespace tars::ui
{
namespace
{

const ImVec4 kRed(1.0f, 0.25f, 0.25f, 1.0f), kGreen(0.35f, 0.9f, 0.35f, 1.0f),
    kAmber(1.0f, 0.75f, 0.2f, 1.0f), kGrey(0.7f, 0.7f, 0.7f, 1.0f);

__attribute__((format(printf, 3, 4))) void item(const char *label, const ImVec4 &colour,
                                                const char *fmt, ...)
{
    ImGui::TextColored(kGrey, "%s", label);
    ImGui::SameLine(0, 4);
    char b[256];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(b, sizeof b, fmt, ap);
    va_end(ap);
    ImGui::TextColored(colour, "%s", b);
    ImGui::SameLine(0, 18);
}

const char *link_name(int8_t l)
{
    switch (l) {
    case 0:
        return "CONNECTING";
    case 1:
        return "OK";
    case 2:
        return "FAULT";
    default:
        return "unknown";
    }
}

} // namespace

bool stop_button(const char *id, float width, float height)
{
    ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.75f, 0.05f, 0.05f, 1));
    ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImVec4(0.95f, 0.1f, 0.1f, 1));
    ImGui::PushStyleColor(ImGuiCol_ButtonActive, ImVec4(1, 0.3f, 0.3f, 1));
    const bool hit = ImGui::Button(id, ImVec2(width, height));
    ImGui::PopStyleColor(3);
    return hit;
}

float draw_hud_bar(tars::client::OperatorSession &s, const FrameInfo &f, int64_t now)
{
    const ImGuiIO &io = ImGui::GetIO();
    const float h = 64;
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, h));
    ImGui::Begin("HUD", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBringToFrontOnFocus);
    const auto &v = s.view();
    if (std::isfinite(f.video_age_ms))
        item("data age", v.video_stale ? kRed : kGreen, v.video_stale ? "%.0f ms STALE" : "%.0f ms",
             f.video_age_ms);
    else
        item("data age", kRed, "no video");
    if (v.cameras_streaming >= 0)
        item("cameras", v.cameras_streaming == v.cameras && !v.status_stale ? kGreen : kAmber,
             "%d/%d streaming%s", v.cameras_streaming, v.cameras, v.status_stale ? " (old)" : "");
    else
        item("cameras", kAmber, "no TARS_STATUS");
    item("robot", v.robot_link == 1 && !v.joints_stale ? kGreen : kRed, "%s%s",
         link_name(v.robot_link), v.joints_stale ? " (stale)" : "");
    item("e-stop", v.estop ? kRed : kGreen, "%s", v.estop ? "ACTIVE" : "clear");
    item("lease", v.lease_other ? kAmber : kGrey, "%s", v.lease.c_str());
    item("plan", v.plan_active ? kAmber : kGrey, "%s",
         v.plan_state.empty() ? "not sent" : v.plan_state.c_str());
    ImGui::NewLine();
    const auto &st = s.state();
    item("frame", kGreen, "%s", tars::op::frame_name(st.frame()));
    item("branch", kGreen, "%s", st.branch().c_str());
    item("steps", kGrey, "%.1f deg, %.1f mm, %.1f deg, speed %.0f%%",
         st.steps().joint_rad * 180 / M_PI, st.steps().linear_m * 1000,
         st.steps().angle_rad * 180 / M_PI, st.steps().speed_pct);
    item("master", st.master_engaged() ? kGreen : kGrey, "%s",
         st.master_engaged() ? "ENGAGED"
         : v.master_seen     ? "not engaged"
                             : "no data");
    item("view", kGrey, "%s%s (V)", f.view, f.fullscreen ? ", fullscreen" : "");
    item("ui", kGrey, "%.0f fps, %s", f.ui_fps, f.renderer);
    ImGui::SetCursorPos(ImVec2(io.DisplaySize.x - 130, 8));
    if (stop_button("STOP (Esc)", 120, 48))
        s.push(tars::op::Event::act(tars::op::Action::kStop, now));
    ImGui::End();
    return h;
}

void draw_fullscreen_overlay(tars::client::OperatorSession &s, float width, float height,
                             int64_t now)
{
    ImGui::SetNextWindowPos(ImVec2(width - 138, 8));
    ImGui::SetNextWindowBgAlpha(0.35f);
    ImGui::Begin("STOP", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_AlwaysAutoResize);
    if (stop_button("STOP (Esc)", 120, 48))
        s.push(tars::op::Event::act(tars::op::Action::kStop, now));
    ImGui::End();
    draw_messages(s, 0, height - 50, width, now, 2, 0.45f);
    draw_confirm_dialog(s, now);
}

void draw_messages(const tars::client::OperatorSession &s, float x0, float y0, float width,
                   int64_t now, size_t lines, float alpha)
{
    const auto &msgs = s.state().messages();
    ImGui::SetNextWindowPos(ImVec2(x0, y0));
    ImGui::SetNextWindowSize(ImVec2(width, 8 + 20.0f * static_cast<float>(lines)));
    ImGui::SetNextWindowBgAlpha(alpha);
    ImGui::Begin("Messages", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing);
    const size_t n = msgs.size(), from = n > lines ? n - lines : 0;
    for (size_t i = from; i < n; i++) {
        const auto &m = msgs[i];
        const ImVec4 c = m.level == tars::op::MessageLevel::kInfo      ? kGrey
                         : m.level == tars::op::MessageLevel::kWarning ? kAmber
                                                                       : kRed;
        // Whole seconds: the panels are redrawn only when they change.
        ImGui::TextColored(c, "%3.0f s ago  %s", std::floor((now - m.at_us) / 1e6), m.text.c_str());
    }
    ImGui::End();
}

} // namespace tars::ui
