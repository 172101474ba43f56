// client/plan/checked_sub.hpp: the C programs' raw, counted subscriptions
// (tars-plan, tars-teleop). A message that decodes reaches the handler; a
// lying one (a count larger than the datagram, a negative one) is counted
// and dropped, and what the generated decoder allocated before it failed
// is freed: it returned without freeing, so a flood leaked up to ~2 KB a
// datagram. make test-asan-safety runs this suite, where LeakSanitizer
// holds it to no leak.
#include "checked_sub.hpp"

#include <lcm/lcm.h>

#include <cstring>
#include <vector>

#include "tars_joint_state_t.h"
#include "tars_master_arm_t.h"

// Last: check.h defines macros (fail, ...) that clash with the C++ library.
#include <check.h>

#include "check_main.h"

// A negative count makes the generated C decoder ask malloc for ~2^64 bytes:
// glibc says NULL and the decoder fails cleanly, as in the programs; ASan's
// allocator would abort instead, unless told to answer as glibc does.
extern "C" const char *__asan_default_options()
{
    return "allocator_may_return_null=1";
}

namespace
{

int g_seen;
void on_joints(const lcm_recv_buf_t *, const char *, const tars_joint_state_t *m, void *)
{
    g_seen += m->num_joints == 6;
}
void on_master(const lcm_recv_buf_t *, const char *, const tars_master_arm_t *m, void *)
{
    g_seen += m->num_joints == 6;
}

template <class Encode, class Msg>
std::vector<uint8_t> encoded(Encode encode, const Msg *m, int size)
{
    std::vector<uint8_t> b(static_cast<size_t>(size));
    ck_assert_int_eq(encode(b.data(), 0, size, m), size);
    return b;
}

} // namespace

START_TEST(lies_are_counted_and_what_they_allocated_is_freed)
{
    lcm_t *lcm = lcm_create("memq://");
    ck_assert_ptr_nonnull(lcm);
    tars::plan::CheckedSub<tars_joint_state_t, tars_joint_state_t_decode,
                           tars_joint_state_t_decode_cleanup>
        js_sub;
    tars::plan::CheckedSub<tars_master_arm_t, tars_master_arm_t_decode,
                           tars_master_arm_t_decode_cleanup>
        ma_sub;
    ck_assert(js_sub.subscribe(lcm, "TARS_JOINT_STATE", on_joints, nullptr));
    ck_assert(ma_sub.subscribe(lcm, "TARS_MASTER_ARM", on_master, nullptr));

    double q[6] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, qd[6] = {0};
    tars_joint_state_t js{};
    js.num_joints = 6;
    js.q = q;
    js.qd = qd;
    std::vector<uint8_t> jb =
        encoded(tars_joint_state_t_encode, &js, tars_joint_state_t_encoded_size(&js));
    int32_t counts[6] = {0};
    tars_master_arm_t ma{};
    ma.num_joints = 6;
    ma.counts = counts;
    ma.q = q;
    std::vector<uint8_t> mb =
        encoded(tars_master_arm_t_encode, &ma, tars_master_arm_t_encoded_size(&ma));

    g_seen = 0;
    ck_assert_int_eq(lcm_publish(lcm, "TARS_JOINT_STATE", jb.data(), unsigned(jb.size())), 0);
    ck_assert_int_eq(lcm_publish(lcm, "TARS_MASTER_ARM", mb.data(), unsigned(mb.size())), 0);
    // joint_state_t's num_joints at 8 + 8 + 8 + 8 + 4 + 1 + 4; master_arm_t's at 34
    const size_t js_n = 8 + 8 + 8 + 8 + 4 + 1 + 4, ma_n = 34;
    for (uint8_t lie : {uint8_t(100), uint8_t(127), uint8_t(0xFF), uint8_t(0x80)}) {
        std::vector<uint8_t> a = jb, b = mb;
        a[js_n] = lie;
        b[ma_n] = lie;
        ck_assert_int_eq(lcm_publish(lcm, "TARS_JOINT_STATE", a.data(), unsigned(a.size())), 0);
        ck_assert_int_eq(lcm_publish(lcm, "TARS_MASTER_ARM", b.data(), unsigned(b.size())), 0);
    }
    while (lcm_handle_timeout(lcm, 0) > 0) {
    }
    ck_assert_int_eq(g_seen, 2);
    ck_assert_uint_eq(js_sub.undecodable(), 4);
    ck_assert_uint_eq(ma_sub.undecodable(), 4);
    js_sub.unsubscribe();
    ma_sub.unsubscribe();
    lcm_destroy(lcm);
}
END_TEST

int main()
{
    Suite *s = suite_create("checked_sub");
    TCase *tc = tcase_create("untrusted");
    tcase_add_test(tc, lies_are_counted_and_what_they_allocated_is_freed);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
