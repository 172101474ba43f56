// Check suite of client/operator's state machine: every key of the map
// (thesis Table 3.1 and ours), refusals at joint limits and singularities
// (never clamped), IK branch kept and cycled, the master arm's engage with
// offset capture, release, staleness and scale, STOP in every state, and the
// send gate. Plans and scripts: test_operator_plan.cpp.
#include "kin/forward.hpp"

#include "test_operator.hpp"

#include "check_main.h"

using namespace opt;

namespace {

tars::kin::RobotModel puma() { return tars::kin::RobotModel::puma560(); }

OperatorState ready_state(const JointVector &q = ready_pose())
{
    OperatorState st(puma(), {});
    measured(st, q);
    ck_assert(st.phantom_q().has_value());
    return st;
}

bool has(const std::vector<Command> &cs, Command c)
{
    for (Command x : cs)
        if (x == c)
            return true;
    return false;
}

} // namespace

START_TEST(function_keys_step_each_joint)
{
    for (int j = 0; j < 6; j++) {
        OperatorState st = ready_state();
        const JointVector q0 = *st.phantom_q();
        press(st, static_cast<Key>(static_cast<int>(Key::kF1) + j));
        JointVector d = *st.phantom_q() - q0;
        for (int i = 0; i < 6; i++)
            ck_assert_double_eq_tol(d[i], i == j ? kDeg : 0.0, 1e-12);
        press(st, static_cast<Key>(static_cast<int>(Key::kF1) + j), {true, false});
        press(st, static_cast<Key>(static_cast<int>(Key::kF1) + j), {true, false});
        d = *st.phantom_q() - q0;
        ck_assert_double_eq_tol(d[j], -kDeg, 1e-12);
    }
}
END_TEST

START_TEST(f7_opens_shift_f7_closes_gripper)
{
    OperatorState st = ready_state();
    press(st, Key::kF7, {true, false});
    ck_assert_double_eq(st.phantom_gripper(), 0.0);
    press(st, Key::kF7);
    ck_assert_double_eq(st.phantom_gripper(), 1.0);
}
END_TEST

START_TEST(pageup_pagedown_translate_tool_in_base_frame)
{
    const char axes[3] = {'X', 'Y', 'Z'};
    const Key axis_keys[3] = {Key::kX, Key::kY, Key::kZ};
    auto m = puma();
    for (int a = 0; a < 3; a++) {
        OperatorState st = ready_state();
        const Eigen::Vector3d p0 = tars::kin::tool_pose(m, *st.phantom_q()).translation();
        st.handle(Event::key_down(axis_keys[a], {}, 1000));
        press(st, Key::kPageUp);
        press(st, Key::kPageUp);
        press(st, Key::kPageDown);
        st.handle(Event::key_up(axis_keys[a], 1000));
        const Eigen::Vector3d d = tars::kin::tool_pose(m, *st.phantom_q()).translation() - p0;
        for (int i = 0; i < 3; i++)
            ck_assert_msg(std::fabs(d[i] - (i == a ? 0.005 : 0.0)) < 1e-9,
                          "PageUp+%c: tool moved (%g, %g, %g) m", axes[a], d[0], d[1], d[2]);
        // The key held first, the axis pressed second: the same chord.
        st.handle(Event::key_down(Key::kPageDown, {}, 1000));
        press(st, axis_keys[a]);
        st.handle(Event::key_up(Key::kPageDown, 1000));
        const Eigen::Vector3d d2 = tars::kin::tool_pose(m, *st.phantom_q()).translation() - p0;
        ck_assert_double_eq_tol(d2[a], 0.0, 1e-9);
    }
    // Without an axis held, PageUp only says how to use it.
    OperatorState st = ready_state();
    const JointVector q0 = *st.phantom_q();
    press(st, Key::kPageUp);
    ck_assert(*st.phantom_q() == q0);
    ck_assert(last_text(st).find("hold X, Y or Z") != std::string::npos);
}
END_TEST

START_TEST(left_right_rotate_about_base_axes)
{
    auto m = puma();
    OperatorState st = ready_state();
    const Eigen::Isometry3d T0 = tars::kin::tool_pose(m, *st.phantom_q());
    st.handle(Event::key_down(Key::kZ, {}, 1000));
    press(st, Key::kLeft); // Table 3.1: left arrow = +ve
    st.handle(Event::key_up(Key::kZ, 1000));
    const Eigen::Isometry3d T1 = tars::kin::tool_pose(m, *st.phantom_q());
    const Eigen::AngleAxisd r(T1.linear() * T0.linear().transpose());
    ck_assert_double_eq_tol(r.angle(), kDeg, 1e-9);
    ck_assert_double_eq_tol(r.axis().z(), 1.0, 1e-6);
    ck_assert_double_eq_tol((T1.translation() - T0.translation()).norm(), 0.0, 1e-9);
    st.handle(Event::key_down(Key::kZ, {}, 1000));
    press(st, Key::kRight);
    st.handle(Event::key_up(Key::kZ, 1000));
    const Eigen::AngleAxisd back(tars::kin::tool_pose(m, *st.phantom_q()).linear() *
                                 T0.linear().transpose());
    ck_assert_double_eq_tol(back.angle(), 0.0, 1e-8);
}
END_TEST

START_TEST(r_cycles_frames_and_tool_frame_moves_along_tool_axes)
{
    auto m = puma();
    OperatorState st = ready_state();
    ck_assert(st.frame() == tars::kin::JogFrame::kBase);
    press(st, Key::kR);
    ck_assert(st.frame() == tars::kin::JogFrame::kWrist);
    press(st, Key::kR);
    ck_assert(st.frame() == tars::kin::JogFrame::kTool);
    const Eigen::Isometry3d T0 = tars::kin::tool_pose(m, *st.phantom_q());
    st.handle(Event::key_down(Key::kZ, {}, 1000));
    press(st, Key::kPageUp);
    st.handle(Event::key_up(Key::kZ, 1000));
    const Eigen::Vector3d d = tars::kin::tool_pose(m, *st.phantom_q()).translation() - T0.translation();
    const Eigen::Vector3d want = T0.linear().col(2) * 0.005;
    ck_assert_double_eq_tol((d - want).norm(), 0.0, 1e-9);
    press(st, Key::kR);
    ck_assert(st.frame() == tars::kin::JogFrame::kBase);
}
END_TEST

START_TEST(home_end_up_down_nudge_registration)
{
    OperatorState st = ready_state();
    const JointVector q0 = *st.phantom_q();
    st.handle(Event::key_down(Key::kY, {}, 1000));
    press(st, Key::kHome);
    press(st, Key::kHome);
    press(st, Key::kEnd);
    st.handle(Event::key_up(Key::kY, 1000));
    ck_assert(has(st.take_commands(), Command::kRegistrationChanged));
    ck_assert_double_eq_tol(st.registration().translation().y(), 0.002, 1e-12);
    ck_assert_double_eq_tol(st.registration().translation().x(), 0.0, 1e-12);
    st.handle(Event::key_down(Key::kX, {}, 1000));
    press(st, Key::kUp);
    st.handle(Event::key_up(Key::kX, 1000));
    const Eigen::AngleAxisd r(st.registration().linear());
    ck_assert_double_eq_tol(r.angle(), 0.1 * kDeg, 1e-12);
    ck_assert_double_eq_tol(r.axis().x(), 1.0, 1e-9);
    st.handle(Event::key_down(Key::kX, {}, 1000));
    press(st, Key::kDown);
    st.handle(Event::key_up(Key::kX, 1000));
    ck_assert_double_eq_tol(Eigen::AngleAxisd(st.registration().linear()).angle(), 0.0, 1e-12);
    ck_assert(*st.phantom_q() == q0); // the arm never moves for a registration nudge
    press(st, Key::kS, {true, true});
    ck_assert(has(st.take_commands(), Command::kSaveRegistration));
}
END_TEST

START_TEST(joint_limit_refused_never_clamped)
{
    auto m = puma();
    JointVector q = ready_pose();
    q[1] = m.limits(1).max - 0.5 * kDeg; // J2 half a degree below its limit
    OperatorState st = ready_state(q);
    press(st, Key::kF2);
    ck_assert(*st.phantom_q() == q); // not moved, and not clamped to the limit
    ck_assert_ptr_nonnull(st.last_message());
    ck_assert(st.last_message()->level == MessageLevel::kRefused);
    ck_assert_msg(last_text(st).find("J2") != std::string::npos &&
                  last_text(st).find("limits") != std::string::npos, "%s", last_text(st).c_str());
    press(st, Key::kF2, {true, false}); // away from the limit is fine
    ck_assert_double_eq_tol((*st.phantom_q())[1], q[1] - kDeg, 1e-12);
}
END_TEST

START_TEST(cartesian_move_into_singularity_refused)
{
    // J5 at 0.8 deg: the wrist is nearly singular; a tool rotation about the
    // base X axis needs a big J4/J6 swing or lands on the singularity.
    JointVector q = jv(0.3, -0.6, 0.4, 0.2, 0.8 * kDeg, -0.3);
    OperatorState st = ready_state(q);
    st.handle(Event::key_down(Key::kX, {}, 1000));
    int refused = 0;
    for (int i = 0; i < 4; i++) {
        const JointVector before = *st.phantom_q();
        press(st, Key::kLeft);
        if (*st.phantom_q() == before) {
            refused++;
            ck_assert_msg(last_text(st).find("singular") != std::string::npos, "%s",
                          last_text(st).c_str());
        }
    }
    st.handle(Event::key_up(Key::kX, 1000));
    ck_assert_int_gt(refused, 0);
    // Straight through the wrist singularity by joint keys is the operator's
    // own explicit choice: allowed (it is how a branch is changed by hand).
}
END_TEST

START_TEST(branch_kept_through_cartesian_moves_and_cycled)
{
    auto m = puma();
    // J4 at 86 deg: the wrist-flipped branch (J4 - 180 deg) is inside J4's limits.
    OperatorState st = ready_state(jv(0.3, -0.6, 0.4, 1.5, 0.8, -0.3));
    const std::string b0 = st.branch();
    ck_assert(b0 != "numeric");
    for (Key a : {Key::kX, Key::kY, Key::kZ}) {
        st.handle(Event::key_down(a, {}, 1000));
        for (int i = 0; i < 8; i++)
            press(st, i % 2 ? Key::kLeft : Key::kPageUp);
        st.handle(Event::key_up(a, 1000));
        ck_assert_msg(st.branch() == b0, "branch %s after Cartesian moves, was %s",
                      st.branch().c_str(), b0.c_str());
    }
    const Eigen::Isometry3d T = tars::kin::tool_pose(m, *st.phantom_q());
    press(st, Key::kB);
    ck_assert_msg(st.branch() != b0, "B: still %s: %s", b0.c_str(), last_text(st).c_str());
    ck_assert(last_text(st).find("IK branch") != std::string::npos);
    const Eigen::Isometry3d T2 = tars::kin::tool_pose(m, *st.phantom_q());
    ck_assert_double_eq_tol((T2.translation() - T.translation()).norm(), 0.0, 1e-9);
    ck_assert_double_eq_tol(Eigen::AngleAxisd(T2.linear() * T.linear().transpose()).angle(), 0,
                            1e-8);
    ck_assert(m.within_limits(*st.phantom_q()));
    // Cycling visits every valid branch and comes back.
    for (int i = 0; i < 8 && st.branch() != b0; i++)
        press(st, Key::kB);
    ck_assert(st.branch() == b0);
}
END_TEST

START_TEST(master_engage_captures_offset_release_freezes)
{
    OperatorState st = ready_state();
    const JointVector qp = *st.phantom_q();
    Event m;
    m.type = Event::Type::kMaster;
    m.master.q = jv(1.0, 0.5, -0.2, 0, 0.3, 0); // far from the phantom
    m.master.link_ok = true;
    m.now_us = 10000;
    st.handle(m); // not enabled yet
    ck_assert(!st.master_engaged());
    ck_assert(*st.phantom_q() == qp);
    m.master.enable = true;
    st.handle(m);
    ck_assert(st.master_engaged());
    ck_assert(*st.phantom_q() == qp); // offset captured: no jump
    m.master.q[0] += 0.1;
    m.now_us += 10000;
    st.handle(m);
    ck_assert_double_eq_tol((*st.phantom_q())[0], qp[0] + 0.1, 1e-12);
    // Released: frozen however the master moves.
    m.master.enable = false;
    m.master.q[0] += 0.2;
    st.handle(m);
    ck_assert(!st.master_engaged());
    ck_assert_double_eq_tol((*st.phantom_q())[0], qp[0] + 0.1, 1e-12);
    // Re-engaged with scale 0.5: a new offset, half the motion.
    st.handle(Event::act(Action::kSetMasterScale, m.now_us, -1, 0.5));
    m.master.enable = true;
    st.handle(m);
    m.master.q[1] += 0.2;
    st.handle(m);
    ck_assert_double_eq_tol((*st.phantom_q())[0], qp[0] + 0.1, 1e-12);
    ck_assert_double_eq_tol((*st.phantom_q())[1], qp[1] + 0.1, 1e-12);
}
END_TEST

START_TEST(master_stale_or_holding_is_not_engaged)
{
    OperatorState st = ready_state();
    Event m;
    m.type = Event::Type::kMaster;
    m.master.q = ready_pose();
    m.master.link_ok = true;
    m.master.enable = true;
    m.now_us = 10000;
    st.handle(m);
    ck_assert(st.master_engaged());
    st.handle(Event::tick(10000 + 150000));
    ck_assert(st.master_engaged());
    st.handle(Event::tick(10000 + 250000)); // 250 ms without a sample
    ck_assert(!st.master_engaged());
    ck_assert(last_text(st).find("stale") != std::string::npos);
    m.now_us = 300000;
    m.master.holding = true; // the server holds the last good sample: a fault
    st.handle(m);
    ck_assert(!st.master_engaged());
    m.master.holding = false;
    m.master.link_ok = false;
    st.handle(m);
    ck_assert(!st.master_engaged());
}
END_TEST

START_TEST(master_beyond_limit_holds_phantom_with_message)
{
    auto m = puma();
    JointVector q = ready_pose();
    q[2] = m.limits(2).max - 0.05;
    OperatorState st = ready_state(q);
    Event e;
    e.type = Event::Type::kMaster;
    e.master.q = JointVector::Zero();
    e.master.link_ok = e.master.enable = true;
    e.now_us = 1000;
    st.handle(e);
    e.master.q[2] = 0.2; // 0.15 rad past the limit
    st.handle(e);
    ck_assert(*st.phantom_q() == q);
    ck_assert(last_text(st).find("J3") != std::string::npos);
}
END_TEST

START_TEST(stop_always_wins_and_send_needs_the_gate)
{
    OperatorState st = ready_state();
    press(st, Key::kReturn, {false, true}); // Ctrl+Return: send
    ck_assert(!st.confirm_pending());
    ck_assert(last_text(st).find("no data yet") != std::string::npos);
    st.set_send_gate(false, "no --key given");
    st.handle(Event::act(Action::kRequestSend, 1000));
    ck_assert(last_text(st).find("no --key given") != std::string::npos);
    st.set_send_gate(true, "");
    st.handle(Event::act(Action::kRequestSend, 1000));
    ck_assert(st.confirm_pending());
    // A dialog is open: F1 does not jog, it cancels; Escape is STOP.
    const JointVector q0 = *st.phantom_q();
    press(st, Key::kF1);
    ck_assert(!st.confirm_pending());
    ck_assert(*st.phantom_q() == q0);
    st.take_commands();
    st.handle(Event::act(Action::kRequestSend, 1000));
    press(st, Key::kEscape);
    auto cs = st.take_commands();
    ck_assert(has(cs, Command::kStop));
    ck_assert(!has(cs, Command::kSend));
    ck_assert(!st.confirm_pending());
    st.handle(Event::act(Action::kRequestSend, 1000));
    press(st, Key::kReturn);
    ck_assert(has(st.take_commands(), Command::kSend));
    // STOP with nothing going on, and in the middle of a chord.
    st.handle(Event::key_down(Key::kX, {}, 1000));
    press(st, Key::kEscape);
    ck_assert(has(st.take_commands(), Command::kStop));
    // Pause/resume follow the robot's plan state.
    press(st, Key::kP);
    ck_assert(st.take_commands().empty());
    st.set_plan_running(true, false);
    press(st, Key::kP);
    ck_assert(has(st.take_commands(), Command::kPause));
    st.set_plan_running(true, true);
    press(st, Key::kP);
    ck_assert(has(st.take_commands(), Command::kResume));
}
END_TEST

START_TEST(view_and_fullscreen_keys_are_commands)
{
    OperatorState st = ready_state();
    press(st, Key::kV);
    press(st, Key::kF11);
    auto cs = st.take_commands();
    ck_assert(has(cs, Command::kCycleView));
    ck_assert(has(cs, Command::kFullscreen));
}
END_TEST

START_TEST(key_repeat_jogs_but_never_inserts_twice)
{
    OperatorState st = ready_state();
    Event e = Event::key_down(Key::kF1, {}, 1000);
    st.handle(e);
    e.repeat = true;
    st.handle(e);
    st.handle(Event::key_up(Key::kF1, 1000));
    ck_assert_double_eq_tol((*st.phantom_q())[0], ready_pose()[0] + 2 * kDeg, 1e-12);
    Event ins = Event::key_down(Key::kInsert, {}, 1000);
    st.handle(ins);
    ins.repeat = true;
    st.handle(ins);
    st.handle(ins);
    ck_assert_uint_eq(st.plan().points.size(), 2);
}
END_TEST

START_TEST(keys_before_any_pose_are_refused)
{
    OperatorState st(puma(), {});
    press(st, Key::kF1);
    ck_assert(!st.phantom_q().has_value());
    ck_assert(last_text(st).find("no phantom yet") != std::string::npos);
    press(st, Key::kInsert);
    ck_assert_uint_eq(st.plan().points.size(), 0);
}
END_TEST

int main()
{
    Suite *s = suite_create("operator");
    TCase *keys = tcase_create("keys");
    tcase_add_test(keys, function_keys_step_each_joint);
    tcase_add_test(keys, f7_opens_shift_f7_closes_gripper);
    tcase_add_test(keys, pageup_pagedown_translate_tool_in_base_frame);
    tcase_add_test(keys, left_right_rotate_about_base_axes);
    tcase_add_test(keys, r_cycles_frames_and_tool_frame_moves_along_tool_axes);
    tcase_add_test(keys, home_end_up_down_nudge_registration);
    tcase_add_test(keys, view_and_fullscreen_keys_are_commands);
    tcase_add_test(keys, key_repeat_jogs_but_never_inserts_twice);
    tcase_add_test(keys, keys_before_any_pose_are_refused);
    suite_add_tcase(s, keys);
    TCase *safety = tcase_create("safety");
    tcase_add_test(safety, joint_limit_refused_never_clamped);
    tcase_add_test(safety, cartesian_move_into_singularity_refused);
    tcase_add_test(safety, branch_kept_through_cartesian_moves_and_cycled);
    tcase_add_test(safety, stop_always_wins_and_send_needs_the_gate);
    suite_add_tcase(s, safety);
    TCase *master = tcase_create("master_arm");
    tcase_add_test(master, master_engage_captures_offset_release_freezes);
    tcase_add_test(master, master_stale_or_holding_is_not_engaged);
    tcase_add_test(master, master_beyond_limit_holds_phantom_with_message);
    suite_add_tcase(s, master);
    add_plan_tests(s);
    return tars_check_run(s);
}
