// Every client loader (robot description, plan, camera_info, camera pose)
// refuses a FIFO, a directory or a device named as its file, at once and by
// name, and still loads the real file beside it. Before, std::ifstream's
// open of a FIFO waited for a writer for ever (tars-client --robot fifo
// hung at start-up with no message).
#include "kin/robot_model.hpp"
#include "plan/plan_file.hpp"
#include "render/camera_model.hpp"

#include <string>

#include "not_regular.h"

#include <check.h> // last: its macros clash with the C++ library
#include "check_main.h"

#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace
{

void expect_refused(bool loaded, const std::string &err, const not_regular_t &n, int i,
                    const char *loader)
{
    ck_assert_msg(!loaded, "%s loaded %s", loader, n.path[i]);
    ck_assert_msg(err.find(n.path[i]) != std::string::npos &&
                      err.find(n.what[i]) != std::string::npos,
                  "%s: %s: '%s' lacks '%s'", loader, n.path[i], err.c_str(), n.what[i]);
}

} // namespace

START_TEST(loaders_refuse_what_is_not_a_file)
{
    not_regular_t n;
    ck_assert_int_eq(not_regular_make(&n), 0);
    const std::string lab = TARS_LAB_CALIB;
    for (int i = 0; i < 3; i++) {
        std::string err;
        expect_refused(tars::kin::load_robot_file(n.path[i], &err).has_value(), err, n, i,
                       "load_robot_file");
        err.clear();
        plan_t *p = tars::plan::load_plan_file(n.path[i], &err);
        expect_refused(p != nullptr, err, n, i, "load_plan_file");
        err.clear();
        tars::render::CameraModel cam;
        expect_refused(tars::render::load_camera_info(n.path[i], &cam, &err), err, n, i,
                       "load_camera_info");
        err.clear();
        Eigen::Isometry3d T;
        expect_refused(tars::render::load_camera_pose(n.path[i], &T, &err), err, n, i,
                       "load_camera_pose");
    }
    not_regular_remove(&n);
    // The regular files still load through the same path.
    std::string err;
    tars::render::CameraModel cam;
    ck_assert_msg(
        tars::render::load_camera(lab + "/left.yaml", lab + "/left_pose.yaml", &cam, &err), "%s",
        err.c_str());
}
END_TEST

int main(void)
{
    Suite *s = suite_create("loader_files");
    TCase *tc = tcase_create("not_regular");
    tcase_add_test(tc, loaders_refuse_what_is_not_a_file);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
