// test_frame_rx: the client decodes untrusted bytes as the server does
// (client/app/frame_rx, frame_decode; issue 14). Each case is a datagram an
// attacker can send: before these checks one of them aborted tars-client
// (std::length_error from a negative size), took it to 2.2 GB (size
// 0x7fffffff) or 2.7 GB (a 1 KB JPEG claiming 30000x30000). The suite runs
// under a 1 GiB address-space limit (not under ASan, which reserves more),
// so a decoder that allocates what a message claims fails here.
#include "frame_decode.hpp"
#include "frame_rx.hpp"
#include "lcm_input.hpp"
#include "untrusted_decode.hpp"
#include "tars/clock_pong_t.hpp"
#include "render/hud.hpp"

#include <sys/resource.h>
#include <turbojpeg.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

// Last: check.h defines macros (fail, ...) that clash with the C++ library.
#include <check.h>
#include "check_main.h"

namespace {

void limit_memory()
{
#if !defined(__SANITIZE_ADDRESS__)
    rlimit r{1ul << 30, 1ul << 30};
    setrlimit(RLIMIT_AS, &r);
#endif
}

tars::stereo_frame_t good_frame(int w = 8, int h = 4)
{
    tars::stereo_frame_t f{};
    f.pair_id = 7;
    for (tars::image_t *im : {&f.left, &f.right}) {
        im->width = int16_t(w);
        im->height = int16_t(h);
        im->stride = w * 3;
        im->format = tars::image_t::FORMAT_RGB24;
        im->size = w * h * 3;
        im->data.assign(size_t(im->size), 100);
    }
    f.joints.num_joints = 6;
    f.joints.q = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
    f.joints.qd.assign(6, 0.0);
    f.joints.gripper = 0.5;
    return f;
}

template <class T> std::vector<uint8_t> encode(const T &m)
{
    std::vector<uint8_t> b(size_t(m.getEncodedSize()));
    ck_assert_int_eq(m.encode(b.data(), 0, int(b.size())), int(b.size()));
    return b;
}

void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = uint8_t(v >> 24);
    p[1] = uint8_t(v >> 16);
    p[2] = uint8_t(v >> 8);
    p[3] = uint8_t(v);
}

// Offsets in an encoded stereo_frame_t (fingerprint 8, header 40, image
// header 33 with size at +29; joints header 34 with num_joints at +33).
constexpr size_t kLeftSize = 8 + 40 + 29;

lcm::ReceiveBuffer rbuf(std::vector<uint8_t> &b)
{
    lcm::ReceiveBuffer r{};
    r.data = b.data();
    r.data_size = uint32_t(b.size());
    return r;
}

} // namespace

START_TEST(a_good_frame_passes_and_round_trips)
{
    auto f = good_frame();
    auto b = encode(f);
    std::string why;
    ck_assert_msg(tars::client::check_stereo_wire(b.data(), b.size(), &why), "%s", why.c_str());
    tars::stereo_frame_t out;
    ck_assert(tars::client::decode_stereo(b.data(), b.size(), &out, &why));
    ck_assert_int_eq(out.pair_id, 7);
    ck_assert(out.left.data == f.left.data);
    ck_assert_int_eq(out.joints.num_joints, 6);
}
END_TEST

START_TEST(negative_and_huge_sizes_are_refused_before_allocating)
{
    limit_memory();
    auto b = encode(good_frame());
    std::string why;
    tars::stereo_frame_t out;
    for (uint32_t bad : {0xFFFFFFFFu, 0x80000000u, 0x7FFFFFFFu, 97u}) {
        auto c = b;
        put_be32(c.data() + kLeftSize, bad);
        ck_assert(!tars::client::decode_stereo(c.data(), c.size(), &out, &why));
        // 97 (one byte too many) shifts what follows: the walk then trips
        // on the right image's size; the others fail on left.size itself.
        ck_assert_msg(why.find(bad == 97u ? ".size" : "left.size") != std::string::npos, "%s",
                      why.c_str());
    }
    // num_joints -1 and 100 (the last header byte before q)
    size_t nj = b.size() - (16 * 6 + 8) - 1;
    for (uint8_t n : {uint8_t(0xFF), uint8_t(100)}) {
        auto c = b;
        c[nj] = n;
        ck_assert(!tars::client::decode_stereo(c.data(), c.size(), &out, &why));
        ck_assert_msg(why.find("num_joints") != std::string::npos, "%s", why.c_str());
    }
    // truncated anywhere, or with bytes after the end
    for (size_t len = 0; len < b.size(); len += 7)
        ck_assert(!tars::client::decode_stereo(b.data(), len, &out, &why));
    auto longer = b;
    longer.push_back(0);
    ck_assert(!tars::client::decode_stereo(longer.data(), longer.size(), &out, &why));
}
END_TEST

START_TEST(random_bytes_with_the_fingerprint_never_throw)
{
    limit_memory();
    auto b = encode(good_frame());
    std::mt19937 rng(14);
    tars::stereo_frame_t out;
    tars::joint_state_t js;
    std::string why;
    for (int i = 0; i < 3000; i++) {
        std::vector<uint8_t> c(size_t(8 + rng() % 400));
        for (auto &x : c)
            x = uint8_t(rng());
        std::memcpy(c.data(), b.data(), 8); // stereo_frame_t's fingerprint
        tars::client::decode_stereo(c.data(), c.size(), &out, &why);
        auto j = encode(js);
        std::memcpy(c.data(), j.data(), 8);
        tars::client::decode_joint_state(c.data(), c.size(), &js, &why);
    }
    // a few bytes flipped in a good frame: decodes or is refused, never throws
    for (int i = 0; i < 3000; i++) {
        auto c = b;
        for (int k = 0; k < 3; k++)
            c[8 + rng() % (c.size() - 8)] ^= uint8_t(1 + rng() % 255);
        tars::client::decode_stereo(c.data(), c.size(), &out, &why);
    }
}
END_TEST

START_TEST(non_finite_joints_are_counted_not_kept)
{
    tars::client::FrameReceiver rx;
    auto good = encode(good_frame());
    auto r = rbuf(good);
    rx.on_stereo(&r, "TARS_STEREO");
    ck_assert(rx.latest != nullptr);
    rx.latest.reset();
    for (double v : {NAN, INFINITY, -INFINITY}) {
        auto f = good_frame();
        f.joints.q[4] = v;
        auto b = encode(f);
        auto rb = rbuf(b);
        rx.on_stereo(&rb, "TARS_STEREO");
        tars::joint_state_t js;
        js.num_joints = 6;
        js.q.assign(6, 0.0);
        js.qd.assign(6, 0.0);
        js.gripper = v;
        auto j = encode(js);
        auto rj = rbuf(j);
        rx.on_joints(&rj, "TARS_JOINT_STATE");
    }
    ck_assert(rx.latest == nullptr);
    ck_assert_int_eq(rx.bad_joints, 3);
    ck_assert_int_eq(rx.bad_joint_state, 3);
    ck_assert_int_eq(rx.bad_since_good, 3);
    ck_assert(!rx.have_joints);
    // garbage on TARS_STEREO is counted as undecodable
    std::vector<uint8_t> junk(100, 0xEE);
    auto rjunk = rbuf(junk);
    rx.on_stereo(&rjunk, "TARS_STEREO");
    ck_assert_int_eq(rx.undecodable, 1);
    ck_assert_int_eq(rx.bad_frames(), 4);
    // the HUD of the next pair shown says it is stale
    tars::render::HudState hs;
    hs.skipped_bad = rx.bad_since_good;
    hs.bad_total = rx.bad_frames();
    bool stale = false;
    for (const auto &l : tars::render::hud_lines(hs))
        stale = stale || l.text.find("STALE") != std::string::npos;
    ck_assert(stale);
    rx.on_stereo(&r, "TARS_STEREO");
    ck_assert(rx.latest != nullptr);
    ck_assert_int_eq(rx.bad_since_good, 0);
}
END_TEST

// A real 16x16 JPEG whose SOF header is rewritten to claim W x H.
std::vector<uint8_t> jpeg_claiming(int w, int h)
{
    tjhandle tj = tjInitCompress();
    std::vector<uint8_t> px(16 * 16 * 3, 128);
    unsigned char *out = nullptr;
    unsigned long len = 0;
    ck_assert_int_eq(tjCompress2(tj, px.data(), 16, 0, 16, TJPF_RGB, &out, &len, TJSAMP_444, 80, 0),
                     0);
    std::vector<uint8_t> j(out, out + len);
    tjFree(out);
    tjDestroy(tj);
    for (size_t i = 0; i + 8 < j.size(); i++)
        if (j[i] == 0xFF && j[i + 1] == 0xC0) { // SOF0: length(2) precision(1) height(2) width(2)
            j[i + 5] = uint8_t(h >> 8);
            j[i + 6] = uint8_t(h);
            j[i + 7] = uint8_t(w >> 8);
            j[i + 8] = uint8_t(w);
            return j;
        }
    ck_abort_msg("no SOF0 marker");
    return j;
}

START_TEST(jpeg_header_is_read_before_pixels)
{
    limit_memory();
    std::string err;
    cv::Mat bgr;
    tars::image_t im;
    im.format = tars::image_t::FORMAT_JPEG;
    im.data = jpeg_claiming(16, 16);
    im.size = int32_t(im.data.size());
    im.width = 16;
    im.height = 16;
    ck_assert_msg(tars::client::decode_image(im, "left", &bgr, &err), "%s", err.c_str());
    ck_assert_int_eq(bgr.cols, 16);
    // 1 KB claiming 30000x30000, declared 16x16: the header says no.
    im.data = jpeg_claiming(30000, 30000);
    ck_assert(!tars::client::decode_image(im, "left", &bgr, &err));
    ck_assert_msg(err.find("JPEG is 30000x30000") != std::string::npos, "%s", err.c_str());
    // ... and declared 30000x30000 too: beyond any image side we accept.
    im.width = 30000;
    im.height = 30000;
    ck_assert(!tars::client::decode_image(im, "left", &bgr, &err));
    ck_assert_msg(err.find("not an image size") != std::string::npos, "%s", err.c_str());
}
END_TEST

START_TEST(calibration_scales_only_at_the_same_aspect_ratio)
{
    tars::render::CameraModel cal;
    cal.width = 640;
    cal.height = 480;
    cal.info_path = "left.yaml";
    cal.K << 500, 0, 320, 0, 510, 240, 0, 0, 1;
    tars::render::CameraModel out;
    std::string why;
    ck_assert(tars::client::fit_calibration(cal, {640, 480}, &out, &why) ==
              tars::client::CalibFit::Same);
    ck_assert(tars::client::fit_calibration(cal, {1280, 960}, &out, &why) ==
              tars::client::CalibFit::Scaled);
    ck_assert_int_eq(out.width, 1280);
    ck_assert_double_eq_tol(out.K(0, 0), 1000, 1e-9);
    ck_assert_double_eq_tol(out.K(1, 1), 1020, 1e-9);
    ck_assert_double_eq_tol(out.K(0, 2), 640, 1e-9);
    ck_assert_double_eq_tol(out.K(1, 2), 480, 1e-9);
    ck_assert_msg(why.find("scaled") != std::string::npos, "%s", why.c_str());
    ck_assert(tars::client::fit_calibration(cal, {640, 360}, &out, &why) ==
              tars::client::CalibFit::Mismatch);
    ck_assert_msg(why.find("left.yaml") != std::string::npos, "%s", why.c_str());
}
END_TEST

// The window client's TARS_MASTER_ARM and TARS_STATUS (LcmInput) and every
// other C++ subscriber (untrusted_decode.hpp): before, a typed subscription
// let the generated decoder resize to a negative int8 count or assign a
// string of length -1 (std::length_error: tars-status and tars-latency
// aborted on one datagram, test_lcm_attack), or allocate what an int32
// count claims. Each lie is counted and dropped; the last good sample stays.
START_TEST(master_arm_and_status_lies_are_counted_not_kept)
{
    limit_memory();
    tars::client::LcmInput in;
    tars::master_arm_t ma{};
    ma.num_joints = 6;
    ma.counts.assign(6, 1);
    ma.q.assign(6, 0.25);
    std::vector<uint8_t> b = encode(ma);
    lcm::ReceiveBuffer r = rbuf(b);
    in.on_master(&r, "TARS_MASTER_ARM");
    ck_assert(in.have_master);
    for (uint8_t lie : {uint8_t(0xFF), uint8_t(0x80), uint8_t(100)}) {
        std::vector<uint8_t> c = b;
        c[8 + 8 + 8 + 4 + 1 + 1 + 4] = lie; // num_joints
        lcm::ReceiveBuffer rc = rbuf(c);
        in.on_master(&rc, "TARS_MASTER_ARM");
    }
    ma.q[2] = NAN;
    std::vector<uint8_t> nan_b = encode(ma);
    lcm::ReceiveBuffer rn = rbuf(nan_b);
    in.on_master(&rn, "TARS_MASTER_ARM");
    ck_assert_int_eq(in.bad_master, 4);
    ck_assert_double_eq(in.last_master.q[2], 0.25);

    tars::server_status_t st{};
    st.num_faults = 1;
    st.faults = {"x"};
    std::vector<uint8_t> sb = encode(st);
    const size_t faults_at = 8 + 8 + 8 + 1 + 8 + 8 + 8 + 4 + 4 + 1 + 4 + 1; // no camera
    for (uint32_t lie : {0xFFFFFFFFu, 0x7FFFFFFFu, 0x10000000u}) {
        std::vector<uint8_t> c = sb;
        put_be32(c.data() + faults_at, lie);
        lcm::ReceiveBuffer rc = rbuf(c);
        in.on_status(&rc, "TARS_STATUS");
    }
    std::vector<uint8_t> c = sb;
    put_be32(c.data() + faults_at + 4, 0); // the fault string's length
    lcm::ReceiveBuffer rc = rbuf(c);
    in.on_status(&rc, "TARS_STATUS");
    ck_assert_int_eq(in.bad_status, 4);
    ck_assert(!in.have_status);
    lcm::ReceiveBuffer rs = rbuf(sb);
    in.on_status(&rs, "TARS_STATUS");
    ck_assert(in.have_status);
    ck_assert_str_eq(in.last_status.faults.at(0).c_str(), "x");

    // The same check for any type: strings of length 0 and -5 behind the
    // fingerprint, and a stereo image claiming 0x7fffffff bytes.
    tars::clock_pong_t pong{};
    pong.sender = "x";
    std::vector<uint8_t> pb = encode(pong);
    for (uint32_t lie : {0u, 0xFFFFFFFBu}) {
        std::vector<uint8_t> pc = pb;
        put_be32(pc.data() + 16, lie);
        tars::clock_pong_t out;
        std::string why;
        ck_assert(!tars::untrusted::decode_untrusted(pc.data(), pc.size(), &out, &why));
        ck_assert_msg(!why.empty(), "no reason for %u", lie);
    }
    std::vector<uint8_t> fb = encode(good_frame());
    put_be32(fb.data() + kLeftSize, 0x7FFFFFFFu);
    tars::stereo_frame_t f;
    std::string why;
    ck_assert(!tars::untrusted::decode_untrusted(fb.data(), fb.size(), &f, &why));
    ck_assert_msg(why.find("left.size 2147483647") != std::string::npos, "%s", why.c_str());
}
END_TEST

int main()
{
    Suite *s = suite_create("frame_rx");
    TCase *tc = tcase_create("untrusted");
    tcase_add_test(tc, a_good_frame_passes_and_round_trips);
    tcase_add_test(tc, negative_and_huge_sizes_are_refused_before_allocating);
    tcase_add_test(tc, random_bytes_with_the_fingerprint_never_throw);
    tcase_add_test(tc, non_finite_joints_are_counted_not_kept);
    tcase_add_test(tc, jpeg_header_is_read_before_pixels);
    tcase_add_test(tc, calibration_scales_only_at_the_same_aspect_ratio);
    tcase_add_test(tc, master_arm_and_status_lies_are_counted_not_kept);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
