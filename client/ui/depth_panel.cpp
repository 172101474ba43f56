// The Depth panel (panels.hpp): the occlusion switch, the stereo obstacles
// switch (the plan check's voxel map), the 3D pointer
// (click the video), the tape measure between the last two points, and
// moving the phantom's tool to the newest point.
#include <cstdio>

#include "imgui.h"
#include "panels.hpp"

namespace tars::ui
{

using tars::op::Action;
using tars::op::Event;

void draw_depth_panel(DepthUi &ui, tars::client::FramePipeline &p, tars::client::OperatorSession &s,
                      float x, float bottom, int64_t now)
{
    // Anchored, not movable: a panel left where the window's old size put
    // it lay over the messages (or mid-video) after a resize.
    ImGui::SetNextWindowPos(ImVec2(x, bottom), ImGuiCond_Always, ImVec2(0, 1));
    ImGui::SetNextWindowSize(ImVec2(300, 0), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowCollapsed(true, ImGuiCond_FirstUseEver);
    if (!ImGui::Begin("Depth (stereo)", nullptr, ImGuiWindowFlags_NoMove)) {
        ImGui::End();
        return;
    }
    std::string err;
    bool occ = p.occlusion();
    if (ImGui::Checkbox("Real objects hide the phantom", &occ) && !p.set_occlusion(occ, &err))
        ui.message = err;
    bool obstacles = p.obstacles_on();
    if (ImGui::Checkbox("Stereo obstacles in the plan check", &obstacles) &&
        !p.set_obstacles(obstacles, &err))
        ui.message = err;
    if (p.obstacles_on()) {
        if (auto vm = p.obstacles())
            ImGui::Text("  %zu voxels of %.0f cm (%d pairs)", vm->occupied(),
                        vm->options().voxel * 100, vm->frames());
        else
            ImGui::Text("  mapping: %d of %d pairs (Send waits)", p.obstacle_pairs(),
                        tars::client::FramePipeline::kObstacleFrames);
    }
    bool pointing = ui.pointing;
    if (ImGui::Checkbox("Point: click the video (one-eye view)", &pointing)) {
        ui.pointing = pointing;
        if (!p.set_depth_always(pointing, &err))
            ui.message = err;
    }
    const auto &pts = p.pointer().points();
    for (size_t k = 0; k < pts.size(); k++)
        ImGui::Text("%c  %.3f %.3f %.3f m (base)", k ? 'B' : 'A', pts[k].p_base.x(),
                    pts[k].p_base.y(), pts[k].p_base.z());
    if (auto t = p.pointer().tape())
        ImGui::Text("tape A-B: %.3f m", *t);
    ImGui::BeginDisabled(pts.empty());
    if (ImGui::Button("Move tool there")) {
        const auto &now_q = s.state().phantom_q();
        std::optional<tars::kin::JointVector> q;
        if (!now_q)
            err = "no phantom pose yet";
        else
            q = p.pointer().move_tool_there(p.robot(), *now_q, &err);
        if (q) {
            Event e = Event::act(Action::kMovePhantomTo, now);
            e.q = *q;
            s.push(e);
        } else {
            ui.message = err;
        }
    }
    ImGui::SameLine();
    if (ImGui::Button("Clear points"))
        p.pointer().clear();
    ImGui::EndDisabled();
    if (!ui.message.empty())
        ImGui::TextWrapped("%s", ui.message.c_str());
    ImGui::End();
}

} // namespace tars::ui
