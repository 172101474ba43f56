#include <cmath>
#include <cstdio>

#include "imgui.h"
#include "panels.hpp"

namespace tars::ui
{
namespace
{

using tars::op::Action;
using tars::op::Event;

const ImVec4 kRed(1.0f, 0.3f, 0.3f, 1.0f), kGreen(0.35f, 0.9f, 0.35f, 1.0f),
    kGrey(0.7f, 0.7f, 0.7f, 1.0f);

void waypoint_table(tars::client::OperatorSession &s, int64_t now)
{
    const auto &st = s.state();
    const auto &pts = st.plan().points;
    const auto &segs = s.check().segments;
    if (!ImGui::BeginTable("waypoints", 5,
                           ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg |
                               ImGuiTableFlags_ScrollY,
                           ImVec2(0, 190)))
        return;
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("#", ImGuiTableColumnFlags_WidthFixed, 28);
    ImGui::TableSetupColumn("t (s)", ImGuiTableColumnFlags_WidthFixed, 52);
    ImGui::TableSetupColumn("dt (s)", ImGuiTableColumnFlags_WidthFixed, 78);
    ImGui::TableSetupColumn("gripper", ImGuiTableColumnFlags_WidthFixed, 96);
    ImGui::TableSetupColumn("segment", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableHeadersRow();
    for (int k = 0; k < static_cast<int>(pts.size()); k++) {
        ImGui::PushID(k);
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        char label[16];
        std::snprintf(label, sizeof label, "%d", k);
        if (ImGui::Selectable(label, st.selected() == k,
                              ImGuiSelectableFlags_SpanAllColumns |
                                  ImGuiSelectableFlags_AllowItemOverlap))
            s.push(Event::act(Action::kSelect, now, k));
        ImGui::TableNextColumn();
        ImGui::Text("%.2f", pts[static_cast<size_t>(k)].t);
        ImGui::TableNextColumn();
        if (k > 0) {
            double dt = pts[static_cast<size_t>(k)].t - pts[static_cast<size_t>(k - 1)].t;
            ImGui::SetNextItemWidth(70);
            ImGui::InputDouble("##dt", &dt, 0, 0, "%.2f");
            if (ImGui::IsItemDeactivatedAfterEdit())
                s.push(Event::act(Action::kSetDuration, now, k, dt));
        } else {
            ImGui::TextColored(kGrey, "start");
        }
        ImGui::TableNextColumn();
        bool open = pts[static_cast<size_t>(k)].gripper > 0.5;
        if (ImGui::Checkbox("##grip", &open))
            s.push(Event::act(Action::kSetGripper, now, k, open ? 1.0 : 0.0));
        ImGui::SameLine();
        ImGui::TextUnformatted(open ? "open" : "closed");
        ImGui::TableNextColumn();
        if (k + 1 < static_cast<int>(pts.size()) && static_cast<size_t>(k) < segs.size()) {
            if (segs[static_cast<size_t>(k)].ok)
                ImGui::TextColored(kGreen, "ok");
            else
                ImGui::TextColored(kRed, "FAIL");
            if (!segs[static_cast<size_t>(k)].ok && ImGui::IsItemHovered())
                ImGui::SetTooltip("%s", segs[static_cast<size_t>(k)].problem.c_str());
        }
        ImGui::PopID();
    }
    ImGui::EndTable();
}

} // namespace

void draw_plan_panel(tars::client::OperatorSession &s, float x0, float y0, float width,
                     float height, int64_t now)
{
    ImGui::SetNextWindowPos(ImVec2(x0, y0));
    ImGui::SetNextWindowSize(ImVec2(width, height));
    ImGui::Begin("Plan", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    const auto &st = s.state();
    ImGui::Text("%s%s", st.plan_path().empty() ? "(no --plan file)" : st.plan_path().c_str(),
                st.plan_dirty() ? "  *unsaved*" : "");
    if (ImGui::Button("Insert"))
        s.push(Event::act(Action::kInsert, now));
    ImGui::SameLine();
    if (ImGui::Button("Delete"))
        s.push(Event::act(Action::kDelete, now));
    ImGui::SameLine();
    if (ImGui::Button("New"))
        s.push(Event::act(Action::kNewPlan, now));
    ImGui::SameLine();
    if (ImGui::Button("Save (Ctrl+S)"))
        s.push(Event::act(Action::kSave, now));
    static char open_path[512] = "";
    ImGui::SetNextItemWidth(width - 90);
    ImGui::InputTextWithHint("##open", "another plan file...", open_path, sizeof open_path);
    ImGui::SameLine();
    if (ImGui::Button("Open")) {
        Event e = Event::act(Action::kOpen, now);
        e.path = open_path;
        s.push(e);
    }
    waypoint_table(s, now);

    // Validation: the server's rules plus collisions, whole plan and per segment.
    const auto &c = s.check();
    ImGui::Separator();
    ImGui::TextColored(c.ok ? kGreen : kRed, "%s", c.ok ? "VALID" : "INVALID");
    ImGui::SameLine();
    ImGui::TextWrapped("%s", c.summary.c_str());
    for (size_t k = 0; k < c.segments.size(); k++)
        if (!c.segments[k].ok)
            ImGui::TextColored(kRed, "segment %zu-%zu: %s", k, k + 1,
                               c.segments[k].problem.c_str());

    // Preview over the live video along plan_sample (what the server runs).
    ImGui::Separator();
    const auto &pv = st.preview();
    const double dur = st.plan_c() ? plan_duration(st.plan_c()) : 0;
    if (ImGui::Button(pv.playing ? "Pause preview" : "Play preview (Space)"))
        s.push(Event::act(Action::kPreviewToggle, now));
    ImGui::SameLine();
    if (ImGui::Button("Phantom"))
        s.push(Event::act(Action::kPreviewStop, now));
    ImGui::SameLine();
    bool loop = pv.loop;
    if (ImGui::Checkbox("loop (L)", &loop))
        s.push(Event::act(Action::kPreviewLoop, now));
    float t = static_cast<float>(pv.t);
    ImGui::SetNextItemWidth(width - 80);
    if (ImGui::SliderFloat("t (s)", &t, 0.0f, static_cast<float>(std::max(dur, 0.01)), "%.2f"))
        s.push(Event::act(Action::kPreviewSeek, now, -1, t));
    float speed = static_cast<float>(pv.speed);
    ImGui::SetNextItemWidth(width - 80);
    if (ImGui::SliderFloat("speed", &speed, 0.1f, 4.0f, "%.1fx"))
        s.push(Event::act(Action::kPreviewSpeed, now, -1, speed));

    // Steps and speed of the phantom.
    ImGui::Separator();
    const auto &sp = st.steps();
    float js = static_cast<float>(sp.joint_rad * 180 / M_PI),
          ls = static_cast<float>(sp.linear_m * 1000),
          as = static_cast<float>(sp.angle_rad * 180 / M_PI),
          pct = static_cast<float>(sp.speed_pct);
    ImGui::SetNextItemWidth(width / 2 - 70);
    if (ImGui::DragFloat("joint deg", &js, 0.1f, 0.1f, 30.0f, "%.1f"))
        s.push(Event::act(Action::kSetJointStep, now, -1, js));
    ImGui::SameLine();
    ImGui::SetNextItemWidth(width / 2 - 70);
    if (ImGui::DragFloat("mm", &ls, 0.5f, 0.5f, 100.0f, "%.1f"))
        s.push(Event::act(Action::kSetLinearStep, now, -1, ls));
    ImGui::SetNextItemWidth(width / 2 - 70);
    if (ImGui::DragFloat("rot deg", &as, 0.1f, 0.1f, 30.0f, "%.1f"))
        s.push(Event::act(Action::kSetAngleStep, now, -1, as));
    ImGui::SameLine();
    ImGui::SetNextItemWidth(width / 2 - 70);
    if (ImGui::DragFloat("speed %", &pct, 1.0f, 1.0f, 100.0f, "%.0f"))
        s.push(Event::act(Action::kSetSpeed, now, -1, pct));

    ImGui::Separator();
    draw_send_panel(s, now);
    ImGui::End();
}

} // namespace tars::ui
