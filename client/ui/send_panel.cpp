#include <cstdio>

#include "imgui.h"
#include "panels.hpp"

namespace tars::ui
{

using tars::op::Action;
using tars::op::Event;

void draw_send_panel(tars::client::OperatorSession &s, int64_t now)
{
    const auto &st = s.state();
    const bool gate = st.send_gate_open();
    ImGui::BeginDisabled(!gate);
    if (ImGui::Button("Send plan... (Ctrl+Return)", ImVec2(220, 32)))
        s.push(Event::act(Action::kRequestSend, now));
    ImGui::EndDisabled();
    if (!gate) {
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(1, 0.75f, 0.2f, 1), "disabled:");
        ImGui::TextWrapped("%s", st.send_gate_reason().c_str());
    }
    const auto &v = s.view();
    if (v.plan_active || !v.plan_state.empty()) {
        ImGui::ProgressBar(static_cast<float>(v.plan_progress), ImVec2(-1, 0),
                           v.plan_state.c_str());
        if (ImGui::Button(v.plan_state.rfind("PAUSED", 0) == 0 ? "Resume (P)" : "Pause (P)"))
            s.push(Event::act(Action::kPauseResume, now));
    }
    // The confirmation: modal, so the STOP button comes inside it too (and
    // Escape is STOP whatever has the focus).
    if (st.confirm_pending() && !ImGui::IsPopupOpen("Send this plan?"))
        ImGui::OpenPopup("Send this plan?");
    if (ImGui::BeginPopupModal("Send this plan?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
        if (!st.confirm_pending()) {
            ImGui::CloseCurrentPopup();
        } else {
            const auto &pts = st.plan().points;
            ImGui::Text("%zu waypoints, %.2f s, signed as the key in --key", pts.size(),
                        pts.empty() ? 0.0 : pts.back().t);
            ImGui::Text("plan hash (SHA-256):");
            const std::string h = s.plan_hash_hex();
            ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", h.substr(0, 32).c_str());
            ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", h.substr(32).c_str());
            ImGui::TextWrapped("%s", s.check().summary.c_str());
            if (ImGui::Button("Send (Return)", ImVec2(140, 32)))
                s.push(Event::act(Action::kConfirmSend, now));
            ImGui::SameLine();
            if (ImGui::Button("Cancel", ImVec2(100, 32)))
                s.push(Event::act(Action::kCancelSend, now));
            ImGui::SameLine();
            if (stop_button("STOP (Esc)", 120, 32))
                s.push(Event::act(Action::kStop, now));
        }
        ImGui::EndPopup();
    }
}

} // namespace tars::ui
