// test_render: the client's renderer (client/render/) and tars-render.
// Simple to complex: calibration and scene files (good and bad), meshes,
// labels and lighting, multi-item overlays, compositing, then registration
// accuracy (test_render_accuracy.cpp) and the tars-render command line.
#include "render/camera_model.hpp"
#include "render/distortion_map.hpp"
#include "render/mesh.hpp"
#include "render/renderer.hpp"
#include "render/scene_file.hpp"

#include <check.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif
#ifndef TARS_RENDER_BIN
#error "TARS_RENDER_BIN must name the tars-render binary"
#endif

#include "render_test_support.hpp"
#include "mem_limit.hpp"
#include "check_main.h"

using tars::render::CameraModel;
using tars::render::DrawStyle;
using tars::render::Overlay;
using tars::render::Renderer;

void add_accuracy_tests(Suite *s);
void add_backend_tests(Suite *s);

namespace {

using tars::render::test::camera;
using tars::render::test::kCams;

std::unique_ptr<Renderer> renderer() { return tars::render::test::osmesa_renderer(); }

// Expects loading to fail with an error naming `file` and containing `field`.
void expect_info_error(const std::string &file, const std::string &field)
{
    CameraModel cam;
    std::string err;
    bool ok = tars::render::load_camera(kCams + file, kCams + "left_pose.yaml", &cam, &err);
    ck_assert_msg(!ok, "%s loaded", file.c_str());
    ck_assert_msg(err.find(kCams + file) != std::string::npos, "error '%s' does not name %s",
                  err.c_str(), file.c_str());
    ck_assert_msg(err.find(field) != std::string::npos, "error '%s' does not name %s",
                  err.c_str(), field.c_str());
    ck_assert_msg(err.find('\n') == std::string::npos, "error is not one line: '%s'", err.c_str());
}

void expect_pose_error(const std::string &file, const std::string &field)
{
    CameraModel cam;
    std::string err;
    bool ok = tars::render::load_camera(kCams + "left.yaml", kCams + file, &cam, &err);
    ck_assert_msg(!ok, "%s loaded", file.c_str());
    ck_assert_msg(err.find(kCams + file) != std::string::npos && err.find(field) != std::string::npos,
                  "error '%s' should name %s and %s", err.c_str(), file.c_str(), field.c_str());
}

// A sphere straight ahead of the camera, in the base frame.
tars::Sphere sphere_ahead(const CameraModel &cam, double x, double y, double z, double r,
                          uint8_t id)
{
    return {cam.T_camera_base.inverse() * Eigen::Vector3d(x, y, z), r, id};
}

} // namespace

START_TEST(camera_info_loads)
{
    CameraModel cam = camera("left.yaml");
    ck_assert_int_eq(cam.width, 640);
    ck_assert_int_eq(cam.height, 480);
    ck_assert_str_eq(cam.camera_name.c_str(), "left");
    ck_assert_double_eq_tol(cam.K(0, 0), 520.0, 1e-12);
    ck_assert_double_eq_tol(cam.K(1, 1), 521.5, 1e-12);
    ck_assert_double_eq_tol(cam.K(0, 2), 318.7, 1e-12);
    ck_assert_double_eq_tol(cam.K(1, 2), 241.3, 1e-12);
    ck_assert_double_eq_tol(cam.dist[0], -0.28, 1e-12);
    ck_assert_double_eq_tol(cam.dist[4], -0.012, 1e-12);
    ck_assert(cam.has_distortion());
    // The camera sits at (2.6, -0.7, 1.2) in the base frame (fixture comment).
    Eigen::Vector3d eye = cam.T_camera_base.inverse().translation();
    ck_assert_double_eq_tol(eye.x(), 2.6, 1e-9);
    ck_assert_double_eq_tol(eye.y(), -0.7, 1e-9);
    ck_assert_double_eq_tol(eye.z(), 1.2, 1e-9);
    CameraModel skew = camera("skew.yaml");
    ck_assert_double_eq_tol(skew.K(0, 1), 3.0, 1e-12);
    ck_assert(!camera("pinhole.yaml").has_distortion());
}
END_TEST

START_TEST(camera_info_errors_name_file_and_field)
{
    expect_info_error("does_not_exist.yaml", "No such file");
    expect_info_error("bad_missing_field.yaml", "camera_matrix: missing field");
    expect_info_error("bad_nonfinite.yaml", "distortion_coefficients");
    expect_info_error("bad_matrix_size.yaml", "camera_matrix.data");
    expect_info_error("bad_rows.yaml", "camera_matrix");
    expect_info_error("bad_fx.yaml", "fx");
    expect_info_error("bad_size.yaml", "image_width");
    expect_info_error("bad_model.yaml", "distortion_model");
    expect_info_error("bad_yaml.yaml", "line");
}
END_TEST

START_TEST(camera_pose_errors_name_file_and_field)
{
    expect_pose_error("does_not_exist.yaml", "No such file");
    expect_pose_error("bad_pose_missing.yaml", "T_camera_base: missing field");
    expect_pose_error("bad_pose_size.yaml", "T_camera_base");
    expect_pose_error("bad_pose_nonfinite.yaml", "T_camera_base.data[11]");
    expect_pose_error("bad_pose_rotation.yaml", "not orthonormal");
}
END_TEST

START_TEST(scene_file_loads_and_rejects)
{
    tars::SceneGeometry g;
    std::string err;
    ck_assert_msg(tars::render::load_scene_file(kCams + "scene.yaml", &g, &err), "%s", err.c_str());
    ck_assert_int_eq(g.spheres.size(), 1);
    ck_assert_int_eq(g.boxes.size(), 2);
    ck_assert_int_eq(g.spheres[0].id, 20);
    ck_assert_double_eq_tol(g.spheres[0].radius, 0.06, 1e-12);
    ck_assert_int_eq(g.boxes[0].id, 21);
    ck_assert_double_eq_tol(g.boxes[0].T_base_box.translation().y(), -0.35, 1e-12);
    ck_assert_double_eq_tol(g.boxes[1].T_base_box.translation().x(), 0.8, 1e-12);

    ck_assert(!tars::render::load_scene_file(kCams + "bad_scene_id.yaml", &g, &err));
    ck_assert_msg(err.find("bad_scene_id.yaml: objects[0].id") != std::string::npos, "%s",
                  err.c_str());
    ck_assert(!tars::render::load_scene_file(kCams + "bad_scene_radius.yaml", &g, &err));
    ck_assert_msg(err.find("bad_scene_radius.yaml: objects[1].radius") != std::string::npos, "%s",
                  err.c_str());
    ck_assert(!tars::render::load_scene_file(kCams + "nope.yaml", &g, &err));
    ck_assert_msg(err.find("nope.yaml") != std::string::npos, "%s", err.c_str());
}
END_TEST

// Found while fuzzing the loaders (issue 14): yaml-cpp builds every value of
// a file before the loader looks at it, so a calibration or scene file of
// 10^6 values took minutes and half a gigabyte to refuse. Now the values are
// counted first: refused within a 128 MB address-space allowance.
START_TEST(huge_yaml_files_refused_before_they_are_built)
{
    limit_address_space(128ul << 20);
    char path[] = "/tmp/tars-hugeyaml-XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    std::string text = "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, "
                       "data: [0";
    for (int k = 1; k < 1000000; ++k)
        text += ", 0";
    text += "]}\n";
    ck_assert(write(fd, text.data(), text.size()) == ssize_t(text.size()));
    close(fd);
    tars::render::CameraModel cam;
    std::string err;
    ck_assert(!tars::render::load_camera_info(path, &cam, &err));
    ck_assert_msg(err == std::string(path) + ":3: more than 200000 values", "%s", err.c_str());
    tars::SceneGeometry g;
    ck_assert(!tars::render::load_scene_file(path, &g, &err));
    ck_assert_msg(err == std::string(path) + ":3: more than 200000 values", "%s", err.c_str());
    // Found by fuzz_scene: a text starting with ',' made yaml-cpp's parser
    // return document after document without reading a byte; the count
    // looked at every one (411 MB and a minute for 103 bytes).
    const std::string comma = ", position: [0.5]objects:\n  - {type: sphere, id: 9, radius: 1}\n";
    std::FILE *f = std::fopen(path, "w");
    std::fputs(comma.c_str(), f);
    std::fclose(f);
    ck_assert(!tars::render::load_scene_file(path, &g, &err));
    ck_assert_msg(err == std::string(path) + ": top level is not a YAML map", "%s", err.c_str());
    ck_assert(!tars::render::load_camera_info(path, &cam, &err));
    ck_assert_msg(err == std::string(path) + ": top level is not a YAML map", "%s", err.c_str());
    std::remove(path);
}
END_TEST

// Thesis §3.4: the sides of an n-segment cylinder are one strip of 2(n+1)
// vertices, each cap a fan of n+2.
START_TEST(cylinder_mesh_is_strip_and_fans)
{
    for (int n : {8, 50, 100}) {
        tars::render::Mesh m = tars::render::unit_cylinder_solid(n);
        ck_assert_int_eq(m.parts.size(), 3);
        ck_assert(m.parts[0].prim == tars::render::Prim::TriangleStrip);
        ck_assert_int_eq(m.parts[0].count, 2 * (n + 1));
        ck_assert(m.parts[1].prim == tars::render::Prim::TriangleFan);
        ck_assert_int_eq(m.parts[1].count, n + 2);
        ck_assert(m.parts[2].prim == tars::render::Prim::TriangleFan);
        ck_assert_int_eq(m.parts[2].count, n + 2);
        // Every side vertex on the unit circle, caps at z = 0 and 1.
        for (int i = 0; i < m.vertex_count(); ++i) {
            double x = m.xyz[3 * i], y = m.xyz[3 * i + 1], z = m.xyz[3 * i + 2];
            ck_assert(z == 0.0f || z == 1.0f);
            double r = std::hypot(x, y);
            ck_assert(std::fabs(r - 1.0) < 1e-6 || r < 1e-9);
        }
    }
}
END_TEST

// Every id 1..255 must come out of the packed GL record exactly, in solid
// (lit) and wire mode.
START_TEST(mask_labels_are_exact)
{
    CameraModel cam = camera("pinhole.yaml");
    tars::SceneGeometry g;
    for (int id = 1; id <= 255; ++id) {
        int i = (id - 1) % 16, j = (id - 1) / 16;
        g.spheres.push_back(sphere_ahead(cam, -0.6 + i * 0.08, -0.45 + j * 0.06, 2.0, 0.02,
                                         static_cast<uint8_t>(id)));
    }
    auto r = renderer();
    for (auto mode : {tars::render::DrawMode::Solid, tars::render::DrawMode::Wire}) {
        DrawStyle st;
        st.mode = mode;
        Overlay ov;
        std::string err;
        ck_assert_msg(r->draw(cam, g, st, &ov, &err), "%s", err.c_str());
        std::set<int> seen;
        for (int v = 0; v < ov.mask.rows; ++v)
            for (int u = 0; u < ov.mask.cols; ++u)
                seen.insert(ov.mask.at<uint8_t>(v, u));
        ck_assert_int_eq(seen.size(), 256); // background + 255 ids, nothing else
    }
}
END_TEST

// A lit sphere facing the camera is brighter at its centre than near its
// rim; inverted winding or normals would make it dark or flat.
START_TEST(solid_lighting_faces_the_camera)
{
    CameraModel cam = camera("pinhole.yaml");
    tars::SceneGeometry g;
    g.spheres.push_back(sphere_ahead(cam, 0, 0, 1.0, 0.2, 9)); // ~104 px radius
    auto r = renderer();
    Overlay ov;
    std::string err;
    DrawStyle st;
    st.r = st.g = st.b = 255;
    ck_assert_msg(r->draw(cam, g, st, &ov, &err), "%s", err.c_str());
    cv::Vec4b centre = ov.bgra.at<cv::Vec4b>(240, 320);
    cv::Vec4b rim = ov.bgra.at<cv::Vec4b>(240, 320 + 98);
    ck_assert_int_eq(centre[3], 255);
    ck_assert_int_gt(centre[1], 200);
    ck_assert_int_lt(rim[1], centre[1] - 60);
    ck_assert_int_eq(ov.mask.at<uint8_t>(240, 320), 9);
    ck_assert_int_eq(ov.mask.at<uint8_t>(240, 320 + 120), 0);
}
END_TEST

// Actual + phantom in one overlay: the nearer one wins the pixel, with its
// own colour and alpha (premultiplied).
START_TEST(two_items_nearest_wins)
{
    CameraModel cam = camera("left.yaml");
    tars::SceneGeometry near_g, far_g;
    near_g.spheres.push_back(sphere_ahead(cam, 0, 0, 1.0, 0.05, 1));
    far_g.spheres.push_back(sphere_ahead(cam, 0.03, 0, 1.5, 0.2, 2));
    DrawStyle red, blue;
    red.r = 255, red.g = 0, red.b = 0, red.alpha = 1.0;
    blue.r = 0, blue.g = 0, blue.b = 255, blue.alpha = 0.5;
    auto r = renderer();
    Overlay ov;
    std::string err;
    // Far item first in the list: depth, not order, decides.
    ck_assert_msg(r->draw(cam, {{&far_g, blue}, {&near_g, red}}, &ov, &err), "%s", err.c_str());
    cv::Point c(cvRound(cam.K(0, 2)), cvRound(cam.K(1, 2)));
    ck_assert_int_eq(ov.mask.at<uint8_t>(c), 1);
    cv::Vec4b px = ov.bgra.at<cv::Vec4b>(c);
    ck_assert_int_eq(px[3], 255);
    ck_assert_int_eq(px[0], 0);   // B
    ck_assert_int_gt(px[2], 150); // R
    cv::Point side(c.x + 60, c.y);
    ck_assert_int_eq(ov.mask.at<uint8_t>(side), 2);
    cv::Vec4b q = ov.bgra.at<cv::Vec4b>(side);
    ck_assert_int_eq(q[3], 128);
    ck_assert_int_le(q[0], 128); // premultiplied: colour <= alpha
    ck_assert_int_gt(q[0], 50);
    ck_assert_int_eq(q[2], 0);
}
END_TEST

START_TEST(draw_rejects_bad_geometry)
{
    CameraModel cam = camera("left.yaml");
    tars::SceneGeometry g;
    g.cylinders.push_back({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, NAN), 0.05, 3});
    auto r = renderer();
    Overlay ov;
    std::string err;
    ck_assert(!r->draw(cam, g, DrawStyle(), &ov, &err));
    ck_assert_msg(err.find("cylinder 0 (id 3)") != std::string::npos, "%s", err.c_str());
    ck_assert(!r->draw(cam, {{nullptr, DrawStyle()}}, &ov, &err));
    ck_assert_msg(err.find("no geometry") != std::string::npos, "%s", err.c_str());
}
END_TEST

// One Renderer serving two cameras alternately gives exactly what one
// Renderer per camera gives (its per-camera maps are cached, not mixed).
START_TEST(one_renderer_serves_both_eyes)
{
    CameraModel a = camera("left.yaml"), b = camera("skew.yaml");
    tars::SceneGeometry g;
    g.spheres.push_back(sphere_ahead(a, 0.1, 0.05, 1.2, 0.1, 5));
    g.boxes.push_back({a.T_camera_base.inverse() * Eigen::Translation3d(-0.3, -0.2, 1.5) *
                           Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()),
                       Eigen::Vector3d(0.2, 0.1, 0.15), 6});
    auto shared = renderer(), ra = renderer(), rb = renderer();
    Overlay oa, ob, sa, sb;
    std::string err;
    ck_assert(ra->draw(a, g, DrawStyle(), &oa, &err));
    ck_assert(rb->draw(b, g, DrawStyle(), &ob, &err));
    for (int k = 0; k < 3; ++k) {
        ck_assert(shared->draw(a, g, DrawStyle(), &sa, &err));
        ck_assert(shared->draw(b, g, DrawStyle(), &sb, &err));
    }
    ck_assert_int_eq(cv::norm(oa.mask, sa.mask, cv::NORM_INF), 0);
    ck_assert_int_eq(cv::norm(ob.mask, sb.mask, cv::NORM_INF), 0);
    ck_assert_int_eq(cv::norm(oa.bgra, sa.bgra, cv::NORM_INF), 0);
    ck_assert_int_gt(cv::norm(oa.mask, ob.mask, cv::NORM_L1), 0); // the cameras differ
}
END_TEST

// Cylinders get as many facets as their size on screen needs (silhouette
// within 0.25 px): fewer far away, more near, never more than `segments`,
// and the picture is the exact 50-facet one but for its 1-px rim.
START_TEST(cylinder_facets_follow_their_size_on_screen)
{
    CameraModel cam = camera("left.yaml");
    auto cyl_at = [&](double z, double radius) {
        tars::SceneGeometry g;
        const Eigen::Isometry3d T_bc = cam.T_camera_base.inverse();
        g.cylinders.push_back({T_bc * Eigen::Vector3d(-0.3 * z / 2, 0.02, z),
                               T_bc * Eigen::Vector3d(0.3 * z / 2, -0.03, z), radius, 4});
        return g;
    };
    auto r = renderer();
    std::string err;
    auto vertices = [&](const tars::SceneGeometry &g, const DrawStyle &st, Overlay *ov) {
        ck_assert_msg(r->draw(cam, g, st, ov, &err), "%s", err.c_str());
        return r->last_stats().vertices_recomputed + r->last_stats().vertices_reused;
    };
    DrawStyle adaptive, exact;
    exact.facet_tol_px = 0;
    Overlay oa, oe;
    const tars::SceneGeometry far_g = cyl_at(2.0, 0.04), near_g = cyl_at(0.4, 0.04);
    const long far_adaptive = vertices(far_g, adaptive, &oa);
    const long far_exact = vertices(far_g, exact, &oe);
    const long near_adaptive = vertices(near_g, adaptive, &oa);
    std::printf("cylinder vertices: 2 m %ld (exactly 50 facets: %ld), 0.4 m %ld\n", far_adaptive,
                far_exact, near_adaptive);
    ck_assert_int_lt(2 * far_adaptive, far_exact); // ~12 px radius: 20 facets, not 50
    ck_assert_int_gt(near_adaptive, far_adaptive);
    ck_assert_int_le(near_adaptive, far_exact);
    // At most `segments`: asking 8 gives 8 either way.
    DrawStyle a8 = adaptive, e8 = exact;
    a8.segments = e8.segments = 8;
    Overlay o8;
    ck_assert_int_eq(vertices(far_g, a8, &o8), vertices(far_g, e8, &o8));
    // The same pixels but for the rim: every mask pixel that differs from
    // the 50-facet render lies on its 1-px boundary band.
    vertices(far_g, adaptive, &oa);
    vertices(far_g, exact, &oe);
    cv::Mat in_e = oe.mask > 0, in_a = oa.mask > 0, diff, band, dil, ero;
    cv::bitwise_xor(in_e, in_a, diff);
    cv::dilate(in_e, dil, cv::Mat());
    cv::erode(in_e, ero, cv::Mat());
    cv::bitwise_xor(dil, ero, band);
    cv::Mat outside;
    cv::bitwise_and(diff, ~band, outside);
    std::printf("cylinder mask: %d of %d pixels differ, %d off the rim\n", cv::countNonZero(diff),
                cv::countNonZero(in_e), cv::countNonZero(outside));
    ck_assert_int_gt(cv::countNonZero(in_e), 2000);
    ck_assert_int_eq(cv::countNonZero(outside), 0);
    ck_assert_int_lt(cv::countNonZero(diff), cv::countNonZero(in_e) / 50);
}
END_TEST

START_TEST(composite_blends_and_checks_size)
{
    Overlay ov;
    ov.bgra = cv::Mat::zeros(2, 3, CV_8UC4);
    ov.mask = cv::Mat::zeros(2, 3, CV_8U);
    ov.bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(10, 20, 30, 255);  // opaque
    ov.bgra.at<cv::Vec4b>(0, 1) = cv::Vec4b(100, 0, 50, 128);  // half, premultiplied
    cv::Mat frame(2, 3, CV_8UC3, cv::Scalar(200, 100, 40));
    std::string err;
    ck_assert_msg(tars::render::composite(frame, ov, &err), "%s", err.c_str());
    ck_assert(frame.at<cv::Vec3b>(0, 0) == cv::Vec3b(10, 20, 30));
    // 100 + 200*127/255 = 199.6, 0 + 100*127/255 = 49.8, 50 + 40*127/255 = 69.9
    ck_assert(frame.at<cv::Vec3b>(0, 1) == cv::Vec3b(200, 50, 70));
    ck_assert(frame.at<cv::Vec3b>(1, 2) == cv::Vec3b(200, 100, 40)); // untouched

    cv::Mat big(480, 640, CV_8UC3, cv::Scalar::all(0));
    ck_assert(!tars::render::composite(big, ov, &err));
    ck_assert_msg(err.find("640x480") != std::string::npos && err.find("3x2") != std::string::npos,
                  "%s", err.c_str());
    cv::Mat gray(2, 3, CV_8U);
    ck_assert(!tars::render::composite(gray, ov, &err));
}
END_TEST

// --- tars-render command line --------------------------------------------

namespace {

std::string g_tmp;

void make_tmp()
{
    char tmpl[] = "/tmp/test_render.XXXXXX";
    ck_assert(mkdtemp(tmpl) != nullptr);
    g_tmp = tmpl;
}

// Runs tars-render with `args`; returns the exit status; stderr into *err_out.
int run_cli(const std::string &args, std::string *err_out)
{
    std::string errf = g_tmp + "/stderr.txt";
    std::string cmd = std::string(TARS_RENDER_BIN) + " " + args + " >/dev/null 2>" + errf;
    int st = std::system(cmd.c_str());
    if (err_out) {
        FILE *f = std::fopen(errf.c_str(), "r");
        err_out->clear();
        char buf[512];
        while (f && std::fgets(buf, sizeof buf, f))
            *err_out += buf;
        if (f)
            std::fclose(f);
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

bool exists(const std::string &p)
{
    struct stat sb;
    return stat(p.c_str(), &sb) == 0;
}

std::string base_args()
{
    return "--camera " + kCams + "left.yaml --pose " + kCams + "left_pose.yaml" +
           " --joints 0.3,0.5,-0.4,0.2,0.6,0.1";
}

} // namespace

START_TEST(cli_renders_image_and_mask)
{
    make_tmp();
    std::string err;
    std::string out = g_tmp + "/out.png", mask = g_tmp + "/mask.png";
    int rc = run_cli(base_args() + " --scene " + kCams + "scene.yaml --segments 8 --out " + out +
                         " --mask " + mask,
                     &err);
    ck_assert_msg(rc == 0, "rc %d: %s", rc, err.c_str());
    cv::Mat img = cv::imread(out, cv::IMREAD_UNCHANGED);
    cv::Mat m = cv::imread(mask, cv::IMREAD_UNCHANGED);
    ck_assert_int_eq(img.cols, 640);
    ck_assert_int_eq(img.rows, 480);
    ck_assert_int_eq(img.type(), CV_8UC3);
    ck_assert_int_eq(m.type(), CV_8U);
    std::set<int> labels;
    for (int v = 0; v < m.rows; ++v)
        for (int u = 0; u < m.cols; ++u)
            labels.insert(m.at<uint8_t>(v, u));
    // Links 4..6 of the PUMA meet in the wrist centre (d5 = d6 = 0), where
    // tars_kin puts equal joint spheres: only one wrist label need show.
    for (int id : {0, 1, 2, 3, 7, 20, 21, 22})
        ck_assert_msg(labels.count(id), "label %d missing from the mask", id);
    ck_assert(labels.count(4) || labels.count(5) || labels.count(6));
    const std::set<int> allowed = {0, 1, 2, 3, 4, 5, 6, 7, 20, 21, 22};
    for (int id : labels)
        ck_assert_msg(allowed.count(id), "unexpected label %d in the mask", id);
    // No background: black wherever nothing is drawn. The colour overlay is
    // warped bilinearly, the mask with nearest neighbour, so colour may
    // reach one pixel beyond the mask.
    cv::Mat near_drawn;
    cv::dilate(m != 0, near_drawn, cv::Mat::ones(3, 3, CV_8U));
    int lit = 0;
    for (int v = 0; v < m.rows; ++v)
        for (int u = 0; u < m.cols; ++u) {
            if (!near_drawn.at<uint8_t>(v, u))
                ck_assert(img.at<cv::Vec3b>(v, u) == cv::Vec3b(0, 0, 0));
            else if (m.at<uint8_t>(v, u))
                lit += img.at<cv::Vec3b>(v, u) != cv::Vec3b(0, 0, 0);
        }
    ck_assert_int_gt(lit, 5000);

    // Over a background of the right size, wire mode.
    std::string bg = g_tmp + "/bg.png";
    cv::imwrite(bg, cv::Mat(480, 640, CV_8UC3, cv::Scalar(30, 60, 90)));
    rc = run_cli(base_args() + " --mode wire --background " + bg + " --out " + out, &err);
    ck_assert_msg(rc == 0, "rc %d: %s", rc, err.c_str());
    img = cv::imread(out, cv::IMREAD_COLOR);
    ck_assert(img.at<cv::Vec3b>(0, 0) == cv::Vec3b(30, 60, 90));
}
END_TEST

START_TEST(cli_errors_are_one_line_and_leave_nothing)
{
    make_tmp();
    std::string err, out = g_tmp + "/out.png";
    std::string bg = g_tmp + "/small.png";
    cv::imwrite(bg, cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)));
    int rc = run_cli(base_args() + " --background " + bg + " --out " + out, &err);
    ck_assert_int_ne(rc, 0);
    ck_assert_msg(err.find("320x240") != std::string::npos && err.find("640x480") != std::string::npos &&
                      err.find("small.png") != std::string::npos,
                  "%s", err.c_str());
    ck_assert(!exists(out));

    rc = run_cli("--camera " + kCams + "bad_nonfinite.yaml --pose " + kCams +
                     "left_pose.yaml --joints 0,0,0,0,0,0 --out " + out,
                 &err);
    ck_assert_int_ne(rc, 0);
    ck_assert_msg(err.find("bad_nonfinite.yaml: distortion_coefficients") != std::string::npos, "%s",
                  err.c_str());
    ck_assert_int_eq(std::count(err.begin(), err.end(), '\n'), 1);

    rc = run_cli("--camera " + kCams + "left.yaml --pose " + kCams +
                     "left_pose.yaml --joints 0,0,zero,0,0,0 --out " + out,
                 &err);
    ck_assert_int_ne(rc, 0);
    ck_assert_msg(err.find("q3") != std::string::npos, "%s", err.c_str());

    rc = run_cli(base_args() + " --scene " + kCams + "bad_scene_id.yaml --out " + out, &err);
    ck_assert_int_ne(rc, 0);
    ck_assert_msg(err.find("objects[0].id") != std::string::npos, "%s", err.c_str());

    rc = run_cli(base_args() + " --out /nonexistent_dir/out.png", &err);
    ck_assert_int_ne(rc, 0);
    ck_assert_msg(err.find("/nonexistent_dir/out.png") != std::string::npos, "%s", err.c_str());
    ck_assert(!exists(out));

    ck_assert_int_eq(run_cli("--help", nullptr), 0);
    ck_assert_int_ne(run_cli("", nullptr), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("render");
    TCase *files = tcase_create("files");
    tcase_add_test(files, camera_info_loads);
    tcase_add_test(files, camera_info_errors_name_file_and_field);
    tcase_add_test(files, camera_pose_errors_name_file_and_field);
    tcase_add_test(files, scene_file_loads_and_rejects);
    tcase_add_test(files, huge_yaml_files_refused_before_they_are_built);
    suite_add_tcase(s, files);

    TCase *draw = tcase_create("draw");
    tcase_set_timeout(draw, 60);
    tcase_add_test(draw, cylinder_mesh_is_strip_and_fans);
    tcase_add_test(draw, mask_labels_are_exact);
    tcase_add_test(draw, solid_lighting_faces_the_camera);
    tcase_add_test(draw, two_items_nearest_wins);
    tcase_add_test(draw, draw_rejects_bad_geometry);
    tcase_add_test(draw, one_renderer_serves_both_eyes);
    tcase_add_test(draw, cylinder_facets_follow_their_size_on_screen);
    tcase_add_test(draw, composite_blends_and_checks_size);
    suite_add_tcase(s, draw);

    add_accuracy_tests(s);
    add_backend_tests(s);

    TCase *cli = tcase_create("cli");
    tcase_set_timeout(cli, 60);
    tcase_add_test(cli, cli_renders_image_and_mask);
    tcase_add_test(cli, cli_errors_are_one_line_and_leave_nothing);
    suite_add_tcase(s, cli);

    return tars_check_run(s);
}
