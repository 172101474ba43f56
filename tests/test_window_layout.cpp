// The window's layout (client/ui/panel_layout.hpp) at every size a window
// may be resized to: the Depth panel's corner above the messages (it grows
// upwards, so it never covers them), the video area above the messages and
// left of the plan panel, the plan panel inside the window; and at the
// default 1280x800 the places the screenshots in docs/operator.md show.
#include "panel_layout.hpp"

#include <vector>

#include "check_main.h"

using tars::ui::panel_layout;
using tars::ui::PanelLayout;

START_TEST(layout_default_window)
{
    const PanelLayout l = panel_layout(1280, 800, 30);
    ck_assert_float_eq(l.plan.x, 850);
    ck_assert_float_eq(l.plan.w, 430);
    ck_assert_float_eq(l.plan.y, 30);
    ck_assert_float_eq(l.plan.h, 770);
    ck_assert_float_eq(l.messages.y, 710);
    ck_assert_float_eq(l.messages.w, 850);
    ck_assert_float_eq(l.video.y, 30);
    ck_assert_float_eq(l.video.h, 678); // 800 - 30 - 92
    ck_assert_float_eq(l.depth_x, 10);
    ck_assert_float_le(l.depth_bottom, l.messages.y);
}
END_TEST

START_TEST(layout_no_overlap_at_any_size)
{
    for (float ww = 200; ww <= 3840; ww += 37)
        for (float wh = 120; wh <= 2160; wh += 41) {
            const PanelLayout l = panel_layout(ww, wh, 30);
            // The Depth panel's bottom edge above the messages' top.
            ck_assert_msg(l.depth_bottom <= l.messages.y && l.depth_bottom >= 30,
                          "%gx%g: depth bottom %g, messages at %g", ww, wh, l.depth_bottom,
                          l.messages.y);
            // The video area: under the bar, above the messages, left of the plan.
            ck_assert_msg(l.video.y >= 30 && l.video.h >= 0 &&
                              (l.video.h == 0 || l.video.y + l.video.h <= l.messages.y) &&
                              l.video.x + l.video.w <= l.plan.x,
                          "%gx%g: video %g,%g %gx%g; messages at %g; plan at %g", ww, wh, l.video.x,
                          l.video.y, l.video.w, l.video.h, l.messages.y, l.plan.x);
            // The messages beside the plan panel, the plan inside the window.
            ck_assert(l.messages.x + l.messages.w <= l.plan.x);
            ck_assert(l.plan.x >= 0 && l.plan.x + l.plan.w <= ww + 1e-3f);
            ck_assert(l.plan.y + l.plan.h <= wh + 1e-3f);
            ck_assert(l.plan.w <= 430 && l.plan.w <= 0.45f * ww + 1e-3f);
        }
}
END_TEST

START_TEST(layout_follows_a_resize)
{
    // 1280x800 to 900x600 (test_window's resize): the Depth panel moves with
    // the messages (it was left at 800's place, over 600's messages).
    const PanelLayout big = panel_layout(1280, 800, 30), small = panel_layout(900, 600, 30);
    ck_assert_float_eq(big.messages.y - big.depth_bottom, small.messages.y - small.depth_bottom);
    ck_assert_float_lt(small.depth_bottom, small.messages.y);
    ck_assert_float_eq(small.plan.x, 900 - 405); // 45 % of 900
    // A window shorter than the bar and the messages: nothing negative.
    const PanelLayout tiny = panel_layout(300, 80, 30);
    ck_assert_float_ge(tiny.video.h, 0);
    ck_assert_float_ge(tiny.messages.y, 30);
    ck_assert_float_ge(tiny.depth_bottom, 30);
}
END_TEST

START_TEST(hud_rows_stay_clear_of_stop)
{
    // The HUD bar's two groups (6 and 6 items) at 1280 px: two rows; at
    // 900 px each group's tail wraps (four rows), every row left of STOP.
    const std::vector<float> w = {95, 160, 90, 110, 90, 120, 90, 160, 330, 130, 130, 150};
    std::vector<bool> nr(w.size(), false);
    nr[6] = true;
    auto check = [&](float limit, int want_rows) {
        const std::vector<int> rows = tars::ui::flow_rows(w, nr, 8, limit, 18);
        ck_assert_int_eq(rows.back() + 1, want_rows);
        ck_assert_int_eq(rows[0], 0);
        ck_assert_int_gt(rows[6], rows[5]); // the second group starts a row
        float x = 8;
        for (size_t i = 0; i < w.size(); i++) {
            if (i > 0 && rows[i] != rows[i - 1]) {
                ck_assert_int_eq(rows[i], rows[i - 1] + 1);
                x = 8;
            }
            ck_assert_msg(x + w[i] <= limit || x == 8, "item %zu ends at %g past %g", i, x + w[i],
                          limit);
            x += w[i] + 18;
        }
    };
    check(1280 - 140, 2);
    check(900 - 140, 4);
    check(340 - 140, 12); // one item a row (the 330 px one wider than it)
    // An item wider than the row gets a row of its own, and the flow goes on.
    const std::vector<int> r = tars::ui::flow_rows({50, 500, 50}, {}, 0, 200, 10);
    ck_assert(r == std::vector<int>({0, 1, 2}));
}
END_TEST

int main()
{
    Suite *s = suite_create("window_layout");
    TCase *t = tcase_create("layout");
    tcase_add_test(t, layout_default_window);
    tcase_add_test(t, layout_no_overlap_at_any_size);
    tcase_add_test(t, layout_follows_a_resize);
    tcase_add_test(t, hud_rows_stay_clear_of_stop);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
