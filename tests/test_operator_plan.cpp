// test_operator, part 2: plan authoring through the state machine (a new
// plan starts at the measured pose, Insert times a waypoint from the speed %,
// Delete retimes), save and load in tars-plan's format (an unparsable file
// keeps the current plan), the preview along plan_sample, per-segment
// checks with the shared validation and collisions, and --script files.
#include <fstream>

#include "kin/forward.hpp"
#include "not_regular.h"
#include "operator/plan_check.hpp"
#include "operator/script.hpp"
#include "plan_file.hpp"

#include "test_operator.hpp"

using namespace opt;

namespace
{

tars::kin::RobotModel puma()
{
    return tars::kin::RobotModel::puma560();
}

} // namespace

START_TEST(new_plan_starts_at_measured_pose_insert_delete)
{
    OperatorState st(puma(), {});
    const JointVector q0 = ready_pose();
    measured(st, q0);
    ck_assert_uint_eq(st.plan().points.size(), 1);
    ck_assert(st.plan().points[0].q == q0);
    ck_assert_double_eq(st.plan().points[0].t, 0.0);
    press(st, Key::kF1);
    press(st, Key::kF1);
    press(st, Key::kInsert);
    ck_assert_uint_eq(st.plan().points.size(), 2);
    const Waypoint &w = st.plan().points[1];
    ck_assert_double_eq_tol(w.q[0] - q0[0], 2 * kDeg, 1e-12);
    ck_assert_double_eq(w.t, segment_time(puma(), q0, w.q, 20));
    ck_assert(w.t >= 0.1);
    press(st, Key::kF3, {true, false});
    press(st, Key::kInsert);
    press(st, Key::kF2);
    press(st, Key::kInsert);
    ck_assert_uint_eq(st.plan().points.size(), 4);
    const double d3 = st.plan().points[3].t - st.plan().points[2].t;
    // Delete waypoint 1: the joined segment is retimed, the last keeps its duration.
    st.handle(Event::act(Action::kDelete, 1000, 1));
    ck_assert_uint_eq(st.plan().points.size(), 3);
    ck_assert_double_eq_tol(st.plan().points[2].t - st.plan().points[1].t, d3, 1e-12);
    ck_assert_double_eq(st.plan().points[1].t, segment_time(puma(), q0, st.plan().points[1].q, 20));
    press(st, Key::kDelete); // the selected (last) one
    ck_assert_uint_eq(st.plan().points.size(), 2);
    // Durations and gripper edited in the list.
    st.handle(Event::act(Action::kSetDuration, 1000, 1, 2.5));
    ck_assert_double_eq(st.plan().points[1].t, 2.5);
    st.handle(Event::act(Action::kSetGripper, 1000, 1, 0.0));
    ck_assert_double_eq(st.plan().points[1].gripper, 0.0);
}
END_TEST

START_TEST(speed_percent_sets_waypoint_time)
{
    auto m = puma();
    const JointVector a = ready_pose();
    JointVector b = a;
    b[0] += 0.5;
    const double t20 = segment_time(m, a, b, 20), t100 = segment_time(m, a, b, 100);
    ck_assert(t20 > t100);
    // A plan timed at 100 % passes the server's velocity and acceleration rules.
    PlanDoc d;
    d.points = {{a, 0, 0}, {b, t100, 0}};
    tars::kin::CollisionChecker cc(m);
    PlanCheck c = check_plan(d, m, cc, {}, std::nullopt);
    ck_assert_msg(c.ok, "%s", c.summary.c_str());
}
END_TEST

START_TEST(ctrl_s_saves_in_tars_plan_format_and_loads_back)
{
    const std::string path = tmp_path("plan.yaml");
    OperatorConfig cfg;
    cfg.plan_path = path;
    OperatorState st(puma(), cfg);
    measured(st, ready_pose());
    press(st, Key::kF1);
    press(st, Key::kF7, {true, false});
    press(st, Key::kInsert);
    press(st, Key::kS, {false, true});
    ck_assert_msg(last_text(st).find("saved 2 waypoints") != std::string::npos, "%s",
                  last_text(st).c_str());
    ck_assert(!st.plan_dirty());
    // tars-plan's own reader takes it, bit for bit.
    std::string err;
    plan_t *p = tars::plan::load_plan_file(path, &err);
    ck_assert_msg(p != nullptr, "%s", err.c_str());
    ck_assert_int_eq(p->num_points, 2);
    for (int i = 0; i < 6; i++)
        ck_assert(plan_q(p, 1)[i] == st.plan().points[1].q[i]);
    ck_assert_double_eq_tol(plan_q(p, 1)[0] - plan_q(p, 0)[0], kDeg, 1e-12);
    ck_assert(p->t[1] == st.plan().points[1].t);
    ck_assert_double_eq(p->gripper[1], 0.0);
    plan_destroy(p);
    // A second client opens it at start.
    OperatorState st2(puma(), cfg);
    st2.load_initial_plan();
    ck_assert_uint_eq(st2.plan().points.size(), 2);
    ck_assert(st2.plan().points[1].q == st.plan().points[1].q);
}
END_TEST

START_TEST(unparsable_plan_keeps_current_plan)
{
    OperatorState st(puma(), {});
    measured(st, ready_pose());
    press(st, Key::kF1);
    press(st, Key::kInsert);
    const int rev = st.plan_revision();
    Event open = Event::act(Action::kOpen, 1000);
    open.path = std::string(TARS_TEST_DATA) + "/plans/bad_q_count.yaml";
    st.handle(open);
    ck_assert_uint_eq(st.plan().points.size(), 2);
    ck_assert_int_eq(st.plan_revision(), rev);
    ck_assert(st.last_message()->level == MessageLevel::kError);
    ck_assert_msg(last_text(st).find("bad_q_count.yaml:") != std::string::npos &&
                      last_text(st).find("current plan kept") != std::string::npos,
                  "%s", last_text(st).c_str());
    open.path = std::string(TARS_TEST_DATA) + "/plans/good.yaml";
    st.handle(open);
    ck_assert_int_gt(st.plan_revision(), rev);
    ck_assert_uint_eq(st.plan().points.size(), 3);
}
END_TEST

START_TEST(save_without_plan_path_is_refused)
{
    OperatorState st(puma(), {});
    measured(st, ready_pose());
    press(st, Key::kS, {false, true});
    ck_assert(last_text(st).find("--plan FILE") != std::string::npos);
}
END_TEST

START_TEST(preview_follows_plan_sample)
{
    OperatorState st(puma(), {});
    measured(st, ready_pose());
    for (int i = 0; i < 10; i++)
        press(st, Key::kF2);
    press(st, Key::kInsert);
    const double dur = st.plan().points.back().t;
    st.handle(Event::tick(1000000));
    press(st, Key::kSpace, {}, 1000000);
    ck_assert(st.preview().playing);
    st.handle(Event::tick(1000000 + static_cast<int64_t>(dur * 0.5e6)));
    ck_assert_double_eq_tol(st.preview().t, dur * 0.5, 1e-6);
    double q[6];
    plan_sample(st.plan_c(), st.preview().t, q, nullptr);
    for (int i = 0; i < 6; i++)
        ck_assert_double_eq_tol((*st.display_q())[i], q[i], 1e-12);
    // Past the end without loop: held at the end, stopped.
    st.handle(Event::tick(1000000 + static_cast<int64_t>(dur * 3e6)));
    ck_assert(!st.preview().playing);
    ck_assert_double_eq(st.preview().t, dur);
    // Scrub, loop and speed.
    st.handle(Event::act(Action::kPreviewSeek, 5000000, -1, dur / 4));
    ck_assert_double_eq(st.preview().t, dur / 4);
    press(st, Key::kL, {}, 5000000);
    st.handle(Event::act(Action::kPreviewSpeed, 5000000, -1, 2.0));
    press(st, Key::kSpace, {}, 5000000);
    st.handle(Event::tick(5000000 + static_cast<int64_t>(dur * 1e6)));
    ck_assert(st.preview().playing);
    ck_assert_double_eq_tol(st.preview().t, std::fmod(dur / 4 + 2 * dur, dur), 1e-6);
    // Moving the phantom ends the preview.
    press(st, Key::kF1, {}, 6000000);
    ck_assert(!st.preview().active);
    ck_assert(*st.display_q() == *st.phantom_q());
}
END_TEST

START_TEST(check_plan_names_failing_segment)
{
    auto m = puma();
    tars::kin::CollisionChecker cc(m);
    const JointVector a = ready_pose();
    JointVector b = a, c = a;
    b[0] += 0.3;
    c[0] += 1.3;
    PlanDoc d;
    d.points = {{a, 0, 1}, {b, segment_time(m, a, b, 50), 1}};
    d.points.push_back({c, d.points[1].t + 0.15, 1}); // 1 rad in 0.15 s: too fast
    PlanCheck r = check_plan(d, m, cc, {}, a);
    ck_assert(!r.ok);
    ck_assert_uint_eq(r.segments.size(), 2);
    ck_assert(r.segments[0].ok);
    ck_assert(!r.segments[1].ok);
    ck_assert_msg(r.segments[1].problem.find("VELOCITY") != std::string::npos ||
                      r.segments[1].problem.find("ACCELERATION") != std::string::npos,
                  "%s", r.segments[1].problem.c_str());
    // The start-state rule: the arm is not where the plan begins.
    d.points.pop_back();
    JointVector elsewhere = a;
    elsewhere[3] += 0.2;
    r = check_plan(d, m, cc, {}, elsewhere);
    ck_assert(!r.ok);
    ck_assert_msg(r.summary.find("START_STATE") != std::string::npos, "%s", r.summary.c_str());
    r = check_plan(d, m, cc, {}, a);
    ck_assert_msg(r.ok, "%s", r.summary.c_str());
    // A box in the arm's way: the segment is flagged as a collision.
    tars::SceneGeometry scene;
    tars::Box box;
    box.T_base_box = Eigen::Isometry3d::Identity();
    box.T_base_box.translation() = tars::kin::tool_pose(m, b).translation();
    box.size = Eigen::Vector3d(0.1, 0.1, 0.1);
    box.id = 8;
    scene.boxes.push_back(box);
    r = check_plan(d, m, cc, scene, a);
    ck_assert(!r.ok);
    ck_assert_msg(r.segments[0].problem.find("collision") != std::string::npos, "%s",
                  r.segments[0].problem.c_str());
}
END_TEST

START_TEST(script_parses_and_plays_in_time)
{
    const std::string path = tmp_path("s.script");
    {
        std::ofstream f(path);
        f << "# a rehearsal\n0.5 key F1\n1.0 down X\n1.1 key PageUp\n1.2 up X\n"
             "1.5 key shift+F7\n2.0 master 0,0.1,0,0,0,0 enable\n2.5 master off\n"
             "3.0 action insert\n3.0 action speed 50\n3.5 open /tmp/x.yaml\n4.0 quit\n";
    }
    std::vector<ScriptLine> lines;
    std::string err;
    ck_assert_msg(load_script(path, &lines, &err), "%s", err.c_str());
    ScriptPlayer p(lines);
    std::vector<Event> ev;
    p.poll(0.4, 1, &ev);
    ck_assert_uint_eq(ev.size(), 0);
    p.poll(0.5, 2, &ev);
    ck_assert_uint_eq(ev.size(), 2); // down + up
    ck_assert(ev[0].type == Event::Type::kKeyDown && ev[0].key == Key::kF1);
    ck_assert(ev[1].type == Event::Type::kKeyUp);
    ev.clear();
    p.poll(1.6, 3, &ev);
    ck_assert_uint_eq(ev.size(), 6); // down X, PageUp down+up, up X, shift+F7 down+up
    ck_assert(ev[4].key == Key::kF7 && ev[4].mods.shift);
    ev.clear();
    p.poll(2.1, 4, &ev);
    p.poll(2.2, 5, &ev); // the master sample repeats like a device's
    ck_assert_uint_eq(ev.size(), 2);
    ck_assert(ev[1].type == Event::Type::kMaster && ev[1].master.enable && ev[1].now_us == 5);
    ev.clear();
    p.poll(3.9, 6, &ev);
    ck_assert_uint_eq(ev.size(), 3);
    ck_assert(ev[1].action == Action::kSetSpeed && ev[1].value == 50);
    ck_assert_str_eq(ev[2].path.c_str(), "/tmp/x.yaml");
    ck_assert(!p.finished());
    p.poll(4.0, 7, &ev);
    ck_assert(p.finished() && p.quit());
    // Driven through the state machine: F1 and the +X move happened.
    OperatorState st(puma(), {});
    measured(st, ready_pose());
    ScriptPlayer q(lines);
    ev.clear();
    q.poll(1.3, 10, &ev);
    for (const Event &e : ev)
        st.handle(e);
    ck_assert_double_eq_tol((*st.phantom_q())[0] - ready_pose()[0], kDeg, 0.01);
}
END_TEST

// `wait send-gate` holds every later line until the gate opens, and the
// lines after it keep their spacing; `wait plan-done` gives up at its
// timeout and says so.
START_TEST(script_waits_hold_the_lines_after_them)
{
    const std::string path = tmp_path("w.script");
    {
        std::ofstream f(path);
        f << "1.0 wait send-gate 30\n1.0 action send\n1.0 action confirm\n1.5 action insert\n"
             "2.0 wait plan-done 2\n2.5 quit\n";
    }
    std::vector<ScriptLine> lines;
    std::string err;
    ck_assert_msg(load_script(path, &lines, &err), "%s", err.c_str());
    ScriptPlayer p(lines);
    std::vector<Event> ev;
    ScriptConditions closed, open;
    open.send_gate_open = true;
    p.poll(0.9, 1, &ev, closed);
    p.poll(1.0, 1, &ev, closed); // the wait begins
    p.poll(5.0, 2, &ev, closed); // the gate stays shut: nothing after the wait
    ck_assert_uint_eq(ev.size(), 0);
    ck_assert(p.take_wait_reports().empty());
    p.poll(6.0, 3, &ev, open); // opens at 6 s: send and confirm now, insert 0.5 s later
    ck_assert_uint_eq(ev.size(), 2);
    ck_assert(ev[0].action == Action::kRequestSend && ev[1].action == Action::kConfirmSend);
    auto reports = p.take_wait_reports();
    ck_assert_uint_eq(reports.size(), 1);
    ck_assert_msg(reports[0] == "waited 5.0 s for send-gate", "%s", reports[0].c_str());
    ck_assert_double_eq_tol(p.held_s(), 5.0, 1e-9);
    p.poll(6.4, 4, &ev, open);
    ck_assert_uint_eq(ev.size(), 2);
    p.poll(6.5, 5, &ev, open);
    ck_assert_uint_eq(ev.size(), 3);
    ck_assert(ev[2].action == Action::kInsert);
    // plan-done never comes: the script goes on 2 s after the wait began.
    p.poll(7.0, 6, &ev, open);
    p.poll(8.9, 7, &ev, open);
    ck_assert(!p.quit());
    p.poll(9.0, 8, &ev, open);
    reports = p.take_wait_reports();
    ck_assert_uint_eq(reports.size(), 1);
    ck_assert_msg(reports[0] == "gave up waiting for plan-done after 2.0 s", "%s",
                  reports[0].c_str());
    p.poll(9.5, 9, &ev, open);
    ck_assert(p.quit());
}
END_TEST

START_TEST(bad_script_lines_named)
{
    const char *bad[][2] = {
        {"0.5 key F13\n", ":1: 'F13' is not a key"},
        {"0.5 key F1\n0.2 key F2\n", ":2: time 0.2 is before"},
        {"x key F1\n", ":1: 'x' is not a time"},
        {"1 master 0,0,0\n", ":1: master: '0,0,0' has 3 angles"},
        {"1 action dance\n", ":1: 'dance' is not an action"},
        {"1 jump\n", ":1: 'jump' is not an event"},
        {"1 wait godot\n", ":1: wait: 'godot' is not a condition"},
        {"1 wait send-gate -3\n", ":1: wait send-gate: '-3' is not a timeout"},
    };
    for (auto &b : bad) {
        const std::string path = tmp_path("bad.script");
        {
            std::ofstream f(path);
            f << b[0];
        }
        std::vector<ScriptLine> lines;
        std::string err;
        ck_assert(!load_script(path, &lines, &err));
        ck_assert_msg(err.find(path + b[1]) != std::string::npos, "%s", err.c_str());
    }
    std::vector<ScriptLine> lines;
    std::string err;
    ck_assert(!load_script("/nonexistent/s.script", &lines, &err));
    ck_assert(err.find("/nonexistent/s.script") != std::string::npos);
    /* A FIFO (no writer), a directory, a device named as the script:
     * refused at once, naming it (a hang fails by Check's timeout). */
    not_regular_t nr;
    ck_assert_int_eq(not_regular_make(&nr), 0);
    for (int i = 0; i < 3; i++) {
        ck_assert(!load_script(nr.path[i], &lines, &err));
        ck_assert_msg(err.find(std::string(nr.path[i]) + ": " + nr.what[i]) != std::string::npos,
                      "%s", err.c_str());
    }
    not_regular_remove(&nr);
}
END_TEST

void add_plan_tests(Suite *s)
{
    TCase *plan = tcase_create("plan");
    tcase_add_test(plan, new_plan_starts_at_measured_pose_insert_delete);
    tcase_add_test(plan, speed_percent_sets_waypoint_time);
    tcase_add_test(plan, ctrl_s_saves_in_tars_plan_format_and_loads_back);
    tcase_add_test(plan, unparsable_plan_keeps_current_plan);
    tcase_add_test(plan, save_without_plan_path_is_refused);
    tcase_add_test(plan, preview_follows_plan_sample);
    tcase_add_test(plan, check_plan_names_failing_segment);
    suite_add_tcase(s, plan);
    TCase *script = tcase_create("script");
    tcase_add_test(script, script_parses_and_plays_in_time);
    tcase_add_test(script, script_waits_hold_the_lines_after_them);
    tcase_add_test(script, bad_script_lines_named);
    suite_add_tcase(s, script);
}
