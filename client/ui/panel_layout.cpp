#include "panel_layout.hpp"

#include <algorithm>

namespace tars::ui
{

PanelLayout panel_layout(float ww, float wh, float bar)
{
    ww = std::max(ww, 0.0f);
    wh = std::max(wh, 0.0f);
    bar = std::clamp(bar, 0.0f, wh);
    PanelLayout l;
    const float panel_w = std::min(kPlanPanelWidth, ww * 0.45f);
    const float left_w = ww - panel_w;
    l.plan = {left_w, bar, panel_w, wh - bar};
    // The messages' own height (draw_messages: 8 px + 20 a line), 2 px apart.
    const float msg_h = 8 + 20.0f * kMessageLines;
    l.messages = {0, std::max(bar, wh - msg_h - 2), left_w, msg_h};
    l.video = {0, bar, left_w, std::max(0.0f, l.messages.y - bar - 2)};
    l.depth_x = 10;
    l.depth_bottom = std::max(bar, l.messages.y - 4);
    return l;
}

std::vector<int> flow_rows(const std::vector<float> &widths, const std::vector<bool> &new_row,
                           float x0, float limit, float gap)
{
    std::vector<int> rows(widths.size(), 0);
    int row = 0;
    float x = x0; // where the next item would start
    for (size_t i = 0; i < widths.size(); i++) {
        const bool first_in_row = x == x0;
        if (!first_in_row && ((i < new_row.size() && new_row[i]) || x + widths[i] > limit)) {
            row++;
            x = x0;
        }
        rows[i] = row;
        x += widths[i] + gap;
    }
    return rows;
}

} // namespace tars::ui
