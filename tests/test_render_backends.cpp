// GL backends (OSMesa vs EGL surfaceless), the backend factory, the fused
// decode + distortion warp against cv::remap, and overlay reuse.
#include "kin/arm_geometry.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/distortion_map.hpp"
#include "render/gl_context.hpp"
#include "render/renderer.hpp"

#include <check.h>

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <unistd.h>

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif
#ifndef TARS_RENDER_BIN
#error "TARS_RENDER_BIN must name the tars-render binary"
#endif

#include "render_test_support.hpp"

using tars::render::CameraModel;
using tars::render::DrawStyle;
using tars::render::Overlay;
using tars::render::Renderer;

void add_backend_tests(Suite *s);

namespace {

using tars::render::test::camera;
using tars::render::test::kCams;

std::unique_ptr<Renderer> renderer(const std::string &backend, std::string *why)
{
    auto ctx = tars::render::make_gl_context(backend, 640, 480, why);
    return ctx ? std::make_unique<Renderer>(std::move(ctx)) : nullptr;
}

// The PUMA in view of the fixture cameras, plus a rotated box.
tars::SceneGeometry arm_scene(double q2)
{
    auto model = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q;
    q << 0.3, q2, -0.4, 0.2, 0.6, 0.1;
    return tars::kin::arm_geometry(model, q, 0.5);
}

// EGL must be tried, but a machine without an EGL driver must not fail the
// suite: the test says loudly that it skipped, unless TARS_REQUIRE_EGL=1
// (CI on a machine known to have libegl-mesa0) turns the skip into a failure.
bool egl_or_skip(const char *test, std::unique_ptr<Renderer> *out)
{
    std::string why;
    *out = renderer("egl", &why);
    if (*out)
        return true;
    const char *req = std::getenv("TARS_REQUIRE_EGL");
    ck_assert_msg(!(req && std::string(req) == "1"), "%s: EGL required but: %s", test,
                  why.c_str());
    std::fprintf(stderr, "SKIP %s: no EGL context: %s\n", test, why.c_str());
    return false;
}

} // namespace

// The factory names what it does not know and builds what it does.
START_TEST(factory_picks_backends_and_names_errors)
{
    std::string err;
    ck_assert(tars::render::make_gl_context("vulkan", 64, 64, &err) == nullptr);
    ck_assert_msg(err.find("'vulkan'") != std::string::npos, "%s", err.c_str());
    ck_assert(tars::render::make_gl_context("osmesa", 0, 64, &err) == nullptr);
    ck_assert_msg(err.find("osmesa") != std::string::npos && err.find("0x64") != std::string::npos,
                  "%s", err.c_str());
    ck_assert(tars::render::make_gl_context("egl", 64, -1, &err) == nullptr);
    ck_assert_msg(err.find("egl") != std::string::npos, "%s", err.c_str());
    auto osm = tars::render::make_gl_context("osmesa", 64, 48, &err);
    ck_assert_msg(osm != nullptr, "%s", err.c_str());
    ck_assert_msg(osm->describe().rfind("osmesa ", 0) == 0, "%s", osm->describe().c_str());
    ck_assert_int_eq(osm->width(), 64);
    auto any = tars::render::make_gl_context("auto", 64, 48, &err);
    ck_assert_msg(any != nullptr, "%s", err.c_str());
    std::fprintf(stderr, "gl auto picked: %s\n", any->describe().c_str());
}
END_TEST

// Both backends draw the PUMA (solid and wire, two items, both fixture
// cameras) to the same label mask and colours. Same Mesa underneath, but a
// different framebuffer path (user buffer vs FBO), so allow rare edge-pixel
// differences rather than demanding identity.
START_TEST(egl_matches_osmesa)
{
    std::unique_ptr<Renderer> egl;
    if (!egl_or_skip("egl_matches_osmesa", &egl))
        return;
    std::string err;
    auto osm = renderer("osmesa", &err);
    ck_assert_msg(osm != nullptr, "%s", err.c_str());
    ck_assert_msg(egl->context().describe().rfind("egl ", 0) == 0, "%s",
                  egl->context().describe().c_str());
    const tars::SceneGeometry arm = arm_scene(0.5), phantom = arm_scene(0.8);
    for (const char *info : {"left.yaml", "skew.yaml"}) {
        const CameraModel cam = camera(info);
        for (auto mode : {tars::render::DrawMode::Solid, tars::render::DrawMode::Wire}) {
            DrawStyle a = DrawStyle::actual(), p = DrawStyle::phantom();
            a.mode = p.mode = mode;
            Overlay oe, oo;
            ck_assert_msg(egl->draw(cam, {{&arm, a}, {&phantom, p}}, &oe, &err), "%s", err.c_str());
            ck_assert_msg(osm->draw(cam, {{&arm, a}, {&phantom, p}}, &oo, &err), "%s", err.c_str());
            const int covered = cv::countNonZero(oo.mask | oe.mask);
            ck_assert_int_gt(covered, 2000); // the arm is really in view
            const int differ = cv::countNonZero(oo.mask != oe.mask);
            ck_assert_msg(differ <= covered / 100, "%s: %d of %d mask pixels differ", info, differ,
                          covered);
            cv::Mat diff;
            cv::absdiff(oo.bgra, oe.bgra, diff);
            const double mean = cv::sum(diff)[0] + cv::sum(diff)[1] + cv::sum(diff)[2];
            ck_assert_msg(mean / (3.0 * covered) < 1.0, "%s: mean colour difference %.3f", info,
                          mean / (3.0 * covered));
            std::fprintf(stderr, "egl vs osmesa, %s %s: %d of %d mask pixels differ\n", info,
                         mode == tars::render::DrawMode::Solid ? "solid" : "wire", differ, covered);
        }
    }
}
END_TEST

// The fused warp gives exactly what decoding the record and calling
// cv::remap (the renderer's former path) gives, on a random record with
// covered blobs, holes and every item/intensity, over the whole image and
// over a sub-rectangle that does not start on a tile boundary.
START_TEST(warp_record_matches_remap)
{
    for (const char *info : {"left.yaml", "skew.yaml"}) {
        const CameraModel cam = camera(info);
        tars::render::DistortionMap map;
        std::string err;
        ck_assert_msg(tars::render::build_distortion_map(cam, &map, &err), "%s", err.c_str());
        ck_assert(!map.identity);
        const int W = map.pinhole_width, H = map.pinhole_height;
        // Record: RGBA, R id, G intensity, B item (0..2), A covered.
        std::mt19937 rng(7);
        cv::Mat rec(H, W, CV_8UC4, cv::Scalar::all(0));
        for (int k = 0; k < 60; ++k) {
            cv::Point c(static_cast<int>(rng() % W), static_cast<int>(rng() % H));
            cv::Scalar v(1 + rng() % 255, rng() % 256, rng() % 3, 255);
            cv::circle(rec, c, 5 + static_cast<int>(rng() % 60), v, cv::FILLED);
        }
        for (int k = 0; k < 3000; ++k) { // speckle: lone covered pixels and holes
            cv::Vec4b &px = rec.at<cv::Vec4b>(static_cast<int>(rng() % H), static_cast<int>(rng() % W));
            px = px[3] ? cv::Vec4b(0, 0, 0, 0)
                       : cv::Vec4b(static_cast<uchar>(1 + rng() % 255), static_cast<uchar>(rng()),
                                   static_cast<uchar>(rng() % 3), 255);
        }
        std::vector<uint32_t> luts(3 * 256);
        for (size_t i = 0; i < luts.size(); ++i)
            luts[i] = static_cast<uint32_t>(rng()) | 0x01000000u;
        // Reference: decode everything, then cv::remap.
        cv::Mat pin_bgra(H, W, CV_8UC4), pin_mask(H, W, CV_8U);
        for (int v = 0; v < H; ++v)
            for (int u = 0; u < W; ++u) {
                const cv::Vec4b r = rec.at<cv::Vec4b>(v, u);
                pin_bgra.at<uint32_t>(v, u) = r[3] ? luts[r[2] * 256 + r[1]] : 0;
                pin_mask.at<uint8_t>(v, u) = r[3] ? r[0] : 0;
            }
        cv::Mat want_bgra, want_mask;
        cv::remap(pin_bgra, want_bgra, map.linear1, map.linear2, cv::INTER_LINEAR,
                  cv::BORDER_CONSTANT, cv::Scalar::all(0));
        cv::remap(pin_mask, want_mask, map.nearest, cv::noArray(), cv::INTER_NEAREST,
                  cv::BORDER_CONSTANT, cv::Scalar::all(0));
        for (const cv::Rect roi : {cv::Rect(0, 0, cam.width, cam.height), cv::Rect(37, 21, 301, 250)}) {
            // The pinhole box the ROI's tiles read, as the renderer computes it.
            cv::Rect src;
            const int T = tars::render::DistortionMap::kTile;
            for (int ty = roi.y / T; ty * T < roi.br().y; ++ty)
                for (int tx = roi.x / T; tx * T < roi.br().x; ++tx)
                    src |= map.tile_src[static_cast<size_t>(ty) * map.tiles_x + tx];
            cv::Mat box = rec(src).clone(); // what read_pixels would return
            cv::Mat got_bgra(cam.height, cam.width, CV_8UC4, cv::Scalar::all(0));
            cv::Mat got_mask(cam.height, cam.width, CV_8U, cv::Scalar::all(0));
            tars::render::warp_record(map, box.data, box.cols, src, luts.data(), roi, &got_bgra,
                                      &got_mask);
            ck_assert_msg(cv::norm(got_bgra(roi), want_bgra(roi), cv::NORM_INF) == 0,
                          "%s: colour differs from cv::remap", info);
            ck_assert_msg(cv::norm(got_mask(roi), want_mask(roi), cv::NORM_INF) == 0,
                          "%s: labels differ from cv::remap", info);
            // Nothing outside the ROI is written.
            cv::Mat outside(cam.height, cam.width, CV_8U, cv::Scalar(255));
            outside(roi).setTo(0);
            ck_assert_int_eq(cv::countNonZero(got_mask & outside), 0);
            ck_assert_int_gt(cv::countNonZero(got_mask(roi)), roi.area() / 20);
        }
    }
}
END_TEST

// An Overlay reused frame after frame (as the client does) only has its old
// ROI cleared: it must equal a fresh one every time, also when the caller
// hands in a dirty image with the default (whole-image) ROI.
START_TEST(reused_overlay_equals_fresh)
{
    std::string err;
    auto r = renderer("osmesa", &err);
    ck_assert_msg(r != nullptr, "%s", err.c_str());
    const CameraModel cam = camera("left.yaml");
    const tars::SceneGeometry big = arm_scene(0.5), moved = arm_scene(1.1), empty;
    Overlay reused;
    reused.bgra = cv::Mat(cam.height, cam.width, CV_8UC4, cv::Scalar::all(77));
    reused.mask = cv::Mat(cam.height, cam.width, CV_8U, cv::Scalar(9));
    for (const tars::SceneGeometry *g : {&big, &moved, &empty, &big}) {
        Overlay fresh;
        ck_assert_msg(r->draw(cam, *g, DrawStyle::actual(), &reused, &err), "%s", err.c_str());
        ck_assert_msg(r->draw(cam, *g, DrawStyle::actual(), &fresh, &err), "%s", err.c_str());
        ck_assert_int_eq(cv::norm(reused.bgra, fresh.bgra, cv::NORM_INF), 0);
        ck_assert_int_eq(cv::norm(reused.mask, fresh.mask, cv::NORM_INF), 0);
        ck_assert(reused.roi == fresh.roi);
        const tars::render::FrameStats &st = r->last_stats();
        ck_assert(st.roi == fresh.roi);
        ck_assert_int_eq(fresh.roi.empty(), g == &empty); // the empty scene touches nothing
    }
}
END_TEST

// tars-render --gl: osmesa renders, an unknown backend is a one-line error
// naming the option, egl renders where EGL exists (else a visible SKIP).
START_TEST(tars_render_gl_option)
{
    const std::string bin = TARS_RENDER_BIN;
    const std::string base = bin + " --camera " + kCams + "left.yaml --pose " + kCams +
                             "left_pose.yaml --joints 0.3,0.5,-0.4,0.2,0.6,0.1";
    char dir[] = "/tmp/tars_render_gl_XXXXXX";
    ck_assert(mkdtemp(dir) != nullptr);
    const std::string out = std::string(dir) + "/o.png";
    ck_assert_int_eq(std::system((base + " --gl osmesa --out " + out + " 2>/dev/null").c_str()), 0);
    const std::string errf = std::string(dir) + "/err.txt";
    int rc = std::system((base + " --gl metal --out " + out + " 2>" + errf).c_str());
    ck_assert_int_ne(rc, 0);
    FILE *f = std::fopen(errf.c_str(), "r");
    ck_assert(f != nullptr);
    char line[512] = {0};
    ck_assert(std::fgets(line, sizeof line, f) != nullptr);
    std::fclose(f);
    ck_assert_msg(std::string(line).find("--gl: 'metal'") != std::string::npos, "%s", line);
    std::string why;
    if (tars::render::make_egl_context(16, 16, &why)) {
        ck_assert_int_eq(std::system((base + " --gl egl --out " + out + " 2>/dev/null").c_str()), 0);
    } else {
        const char *req = std::getenv("TARS_REQUIRE_EGL");
        ck_assert_msg(!(req && std::string(req) == "1"),
                      "tars-render --gl egl: EGL required but: %s", why.c_str());
        std::fprintf(stderr, "SKIP tars-render --gl egl: %s\n", why.c_str());
    }
    std::remove(out.c_str());
    std::remove(errf.c_str());
    rmdir(dir);
}
END_TEST

void add_backend_tests(Suite *s)
{
    TCase *tc = tcase_create("backends");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, factory_picks_backends_and_names_errors);
    tcase_add_test(tc, egl_matches_osmesa);
    tcase_add_test(tc, warp_record_matches_remap);
    tcase_add_test(tc, reused_overlay_equals_fresh);
    tcase_add_test(tc, tars_render_gl_option);
    suite_add_tcase(s, tc);
}
