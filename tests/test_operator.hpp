// Shared helpers of the test_operator suite (test_operator*.cpp).
#pragma once

#include <string>

#include "operator/operator_state.hpp"

// Last: check.h defines macros (fail, ...) that clash with the C++ library.
#include <check.h>

namespace opt {

using tars::kin::JointVector;
using namespace tars::op;

constexpr double kDeg = M_PI / 180;

inline JointVector jv(double a, double b, double c, double d, double e, double f)
{
    JointVector q;
    q << a, b, c, d, e, f;
    return q;
}

// A comfortable PUMA pose away from every singularity and limit.
inline JointVector ready_pose() { return jv(0.3, -0.6, 0.4, 0.2, 0.8, -0.3); }

inline void press(OperatorState &st, Key k, Mods m = {}, int64_t now = 1000)
{
    st.handle(Event::key_down(k, m, now));
    st.handle(Event::key_up(k, now));
}

inline void measured(OperatorState &st, const JointVector &q, int64_t now = 1000)
{
    Event e;
    e.type = Event::Type::kMeasured;
    e.q = q;
    e.gripper = 1;
    e.now_us = now;
    st.handle(e);
}

inline std::string last_text(const OperatorState &st)
{
    return st.last_message() ? st.last_message()->text : std::string();
}

inline std::string tmp_path(const char *name)
{
    char tmpl[] = "/tmp/tars-op-XXXXXX";
    char *d = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(d);
    return std::string(d) + "/" + name;
}

} // namespace opt

void add_plan_tests(Suite *s);
