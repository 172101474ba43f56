// tars-calib stereo: the command line around calibrate_stereo().
#include "calib/cmd.hpp"

#include "calib/cli_args.hpp"
#include "calib/stereo_calib.hpp"
#include "calib/stereo_report.hpp"

#include <opencv2/aruco/dictionary.hpp>

#include <cstdio>
#include <string>

namespace tars::calib
{

namespace
{

void stereo_usage(FILE *f)
{
    std::fprintf(
        f, "usage: tars-calib stereo --left GLOB --right GLOB --board CxR --square M --out DIR\n"
           "                         [--charuco MARKER_M] [--dictionary N] [--min-views N]\n"
           "                         [--drop-outliers] [--fix-intrinsics] [--k3]\n"
           "  Calibrates a stereo pair from photographs of a board. Images are paired by\n"
           "  sorted name; a pair is used when the board is found in both.\n"
           "  --board CxR       inner corners (OpenCV's count), e.g. 9x6\n"
           "  --square M        square edge in metres\n"
           "  --charuco M       a ChArUco board with C+1 x R+1 squares, markers M metres\n"
           "  --dictionary N    its cv::aruco predefined dictionary (default 0, DICT_4X4_50)\n"
           "  --min-views N     usable pairs needed (default 6)\n"
           "  --drop-outliers   drop views whose RMS is far above the median (default: only\n"
           "                    report them by name)\n"
           "  --fix-intrinsics  write stereoCalibrate with per-camera intrinsics held (both\n"
           "                    modes are always computed and reported; default: refined)\n"
           "  --k3              also estimate k3 (default k3 = 0)\n"
           "  Writes DIR/left.yaml, right.yaml (ROS camera_info with R and P), stereo.yaml\n"
           "  (T_right_left), report.json, report.png; all or nothing.\n"
           "  Exit: 0 done, 1 bad images (named), 2 usage or board error.\n");
}

} // namespace

int cmd_stereo(int argc, char **argv)
{
    StereoOptions o;
    std::string out, v;
    bool have_board = false, have_square = false;
    double charuco_marker = 0;
    for (int i = 0; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            stereo_usage(stdout);
            return 0;
        } else if (a == "--left" || a == "--right" || a == "--out" || a == "--board" ||
                   a == "--square" || a == "--min-views" || a == "--charuco" ||
                   a == "--dictionary") {
            if (!take_value(argc, argv, i, &v))
                return 2;
            std::string e;
            if (a == "--left")
                o.left_glob = v;
            else if (a == "--right")
                o.right_glob = v;
            else if (a == "--out")
                out = v;
            else if (a == "--board") {
                if (!parse_board_size(v, &o.board.cols, &o.board.rows, &e)) {
                    std::fprintf(stderr, "tars-calib: --board %s\n", e.c_str());
                    return 2;
                }
                have_board = true;
            } else if (a == "--square") {
                if (!parse_double(a, v, 1e-4, 10, &o.board.square))
                    return 2;
                have_square = true;
            } else if (a == "--min-views") {
                if (!parse_int(a, v, 3, 10000, &o.min_views))
                    return 2;
            } else if (a == "--charuco") {
                if (!parse_double(a, v, 1e-5, 10, &charuco_marker))
                    return 2;
            } else if (a == "--dictionary") {
                if (!parse_int(a, v, 0, cv::aruco::DICT_ARUCO_ORIGINAL, &o.board.dictionary))
                    return 2;
            }
        } else if (a == "--drop-outliers") {
            o.drop_outliers = true;
        } else if (a == "--fix-intrinsics") {
            o.fix_intrinsics = true;
        } else if (a == "--k3") {
            o.estimate_k3 = true;
        } else {
            std::fprintf(stderr, "tars-calib: stereo: unknown argument '%s' (see --help)\n",
                         a.c_str());
            return 2;
        }
    }
    const char *missing = o.left_glob.empty()    ? "--left GLOB"
                          : o.right_glob.empty() ? "--right GLOB"
                          : !have_board          ? "--board CxR"
                          : !have_square         ? "--square M"
                          : out.empty()          ? "--out DIR"
                                                 : nullptr;
    if (missing) {
        std::fprintf(stderr, "tars-calib: stereo: %s is required (see --help)\n", missing);
        return 2;
    }
    if (charuco_marker > 0) {
        if (charuco_marker >= o.board.square) {
            std::fprintf(stderr,
                         "tars-calib: --charuco %g: the marker must be smaller than the "
                         "square (%g m)\n",
                         charuco_marker, o.board.square);
            return 2;
        }
        o.board.kind = Board::Kind::charuco;
        o.board.marker = charuco_marker;
    }
    StereoResult r;
    std::string err;
    int rc = calibrate_stereo(o, &r, &err, [](const std::string &line) {
        std::printf("tars-calib: %s\n", line.c_str());
        std::fflush(stdout);
    });
    if (rc) {
        std::fprintf(stderr, "tars-calib: %s; nothing written to %s\n", err.c_str(), out.c_str());
        return rc;
    }
    if (!write_stereo_outputs(out, r, &err)) {
        std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
        return 1;
    }
    std::printf("tars-calib: wrote %s/{left,right,stereo}.yaml, report.json, report.png: "
                "RMS left %.4f right %.4f stereo %.4f px, baseline %.2f mm\n",
                out.c_str(), r.cam[0].rms, r.cam[1].rms, r.rms_stereo, r.baseline_m * 1e3);
    return 0;
}

} // namespace tars::calib
