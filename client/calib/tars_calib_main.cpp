// tars-calib: stereo calibration, robot-base registration and calibration
// imports (docs/calibration.md).
#include "calib/cmd.hpp"

#include <cstdio>
#include <string>

namespace
{

void usage(FILE *f)
{
    std::fprintf(
        f,
        "usage: tars-calib stereo --left GLOB --right GLOB --board CxR --square M --out DIR\n"
        "       tars-calib stereo --lcm URL --board CxR --square M --out DIR [--views N]\n"
        "  stereo calibration from board photographs, or live from TARS_STEREO ->\n"
        "  left.yaml, right.yaml, stereo.yaml, report.json, report.png\n"
        "usage: tars-calib register --lcm URL --intrinsics DIR --key FILE --out DIR [--poses N]\n"
        "  the robot base in each camera from a marker on the gripper -> left_pose.yaml,\n"
        "  right_pose.yaml, flange_marker.yaml\n"
        "usage: tars-calib import opencv|kalibr FILES... --out DIR\n"
        "  OpenCV stereo_calib intrinsics.yml + extrinsics.yml, or a Kalibr camchain.yaml\n"
        "  -> left.yaml, right.yaml, stereo.yaml\n"
        "  COMMAND --help  details of one command. Exit: 0 done, 1 failure, 2 usage.\n");
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    std::string cmd = argv[1];
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
        usage(stdout);
        return 0;
    }
    if (cmd == "stereo")
        return tars::calib::cmd_stereo(argc - 2, argv + 2);
    if (cmd == "import")
        return tars::calib::cmd_import(argc - 2, argv + 2);
    if (cmd == "register")
        return tars::calib::cmd_register(argc - 2, argv + 2);
    std::fprintf(stderr, "tars-calib: unknown command '%s'\n", cmd.c_str());
    usage(stderr);
    return 2;
}
