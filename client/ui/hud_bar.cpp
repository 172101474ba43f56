#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>
#include <vector>

#include "imgui.h"
#include "panel_layout.hpp"
#include "panels.hpp"
#include "operator/phantom_jog.hpp"

namespace tars::ui
{
namespace
{

const ImVec4 kRed(1.0f, 0.25f, 0.25f, 1.0f), kGreen(0.35f, 0.9f, 0.35f, 1.0f),
    kAmber(1.0f, 0.75f, 0.2f, 1.0f), kGrey(0.7f, 0.7f, 0.7f, 1.0f);

// The bar's items, collected first so that they can be flowed into rows
// that stay clear of the STOP button (flow_rows) at any window width.
struct HudItem {
    const char *label;
    ImVec4 colour;
    std::string value;
    bool new_row; // the second group starts a row of its own
};

class HudItems
{
  public:
    __attribute__((format(printf, 4, 5))) void add(const char *label, const ImVec4 &colour,
                                                   const char *fmt, ...)
    {
        char b[256];
        va_list ap;
        va_start(ap, fmt);
        std::vsnprintf(b, sizeof b, fmt, ap);
        va_end(ap);
        items_.push_back({label, colour, b, next_new_row_});
        next_new_row_ = false;
    }
    void new_row()
    {
        next_new_row_ = true;
    }
    // Flows them into rows from x0, kept left of `limit` (window
    // coordinates); returns the rows used. Before the window is begun, so
    // that its height can be the rows'.
    int layout(float x0, float limit)
    {
        std::vector<float> w;
        std::vector<bool> nr;
        for (const HudItem &it : items_) {
            w.push_back(ImGui::CalcTextSize(it.label).x + kLabelGap +
                        ImGui::CalcTextSize(it.value.c_str()).x);
            nr.push_back(it.new_row);
        }
        rows_ = flow_rows(w, nr, x0, limit, kItemGap);
        return rows_.empty() ? 0 : rows_.back() + 1;
    }
    // Draws them, in the rows layout() gave, from the window's cursor.
    void draw() const
    {
        for (size_t i = 0; i < items_.size(); i++) {
            if (i > 0 && rows_[i] == rows_[i - 1])
                ImGui::SameLine(0, kItemGap);
            ImGui::TextColored(kGrey, "%s", items_[i].label);
            ImGui::SameLine(0, kLabelGap);
            ImGui::TextColored(items_[i].colour, "%s", items_[i].value.c_str());
        }
    }

  private:
    static constexpr float kLabelGap = 4, kItemGap = 18;
    std::vector<HudItem> items_;
    std::vector<int> rows_;
    bool next_new_row_ = false;
};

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
    const auto &v = s.view();
    HudItems bar;
    if (std::isfinite(f.video_age_ms))
        bar.add("data age", v.video_stale ? kRed : kGreen,
                v.video_stale ? "%.0f ms STALE" : "%.0f ms", f.video_age_ms);
    else
        bar.add("data age", kRed, "no video");
    if (v.cameras_streaming >= 0)
        bar.add("cameras", v.cameras_streaming == v.cameras && !v.status_stale ? kGreen : kAmber,
                "%d/%d streaming%s", v.cameras_streaming, v.cameras,
                v.status_stale ? " (old)" : "");
    else
        bar.add("cameras", kAmber, "no TARS_STATUS");
    bar.add("robot", v.robot_link == 1 && !v.joints_stale ? kGreen : kRed, "%s%s",
            link_name(v.robot_link), v.joints_stale ? " (stale)" : "");
    bar.add("e-stop", v.estop ? kRed : kGreen, "%s", v.estop ? "ACTIVE" : "clear");
    bar.add("lease", v.lease_other ? kAmber : kGrey, "%s", v.lease.c_str());
    bar.add("plan", v.plan_active ? kAmber : kGrey, "%s",
            v.plan_state.empty() ? "not sent" : v.plan_state.c_str());
    bar.new_row();
    const auto &st = s.state();
    bar.add("frame", kGreen, "%s", tars::op::frame_name(st.frame()));
    bar.add("branch", kGreen, "%s", st.branch().c_str());
    bar.add("steps", kGrey, "%.1f deg, %.1f mm, %.1f deg, speed %.0f%%",
            st.steps().joint_rad * 180 / M_PI, st.steps().linear_m * 1000,
            st.steps().angle_rad * 180 / M_PI, st.steps().speed_pct);
    bar.add("master", st.master_engaged() ? kGreen : kGrey, "%s",
            st.master_engaged() ? "ENGAGED"
            : v.master_seen     ? "not engaged"
                                : "no data");
    bar.add("view", kGrey, "%s%s (V)", f.view, f.fullscreen ? ", fullscreen" : "");
    bar.add("ui", kGrey, "%.0f fps, %s", f.ui_fps, f.renderer);
    // Two rows at the usual widths, more when the window is narrow.
    const float stop_x = io.DisplaySize.x - 130, pad = ImGui::GetStyle().WindowPadding.y;
    const int rows = bar.layout(ImGui::GetStyle().WindowPadding.x, stop_x - 10);
    const float h = std::max(64.0f, 2 * pad + rows * ImGui::GetTextLineHeightWithSpacing());
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, h));
    ImGui::Begin("HUD", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBringToFrontOnFocus);
    bar.draw();
    ImGui::SetCursorPos(ImVec2(stop_x, 8));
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
