// test_overlay: the last parts of the AR overlay (docs/rendering.md):
// per-link vertex reuse, collision highlighting, plan ghost and trail, and
// the rectified-video option, red at joints beyond their limits and on
// failing plan segments. One suite per source file.
#include "test_overlay.hpp"

#include <cstdlib>

int main()
{
    SRunner *sr = srunner_create(overlay_cache_suite());
    srunner_add_suite(sr, overlay_plan_suite());
    srunner_add_suite(sr, overlay_collision_suite());
    srunner_add_suite(sr, overlay_rectify_suite());
    srunner_add_suite(sr, overlay_limits_suite());
    srunner_add_suite(sr, overlay_reuse_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
