// tars-calib stereo: the command line around calibrate_stereo().
#include "calib/cmd.hpp"

#include "calib/cli_args.hpp"
#include "calib/stereo_calib.hpp"
#include "calib/stereo_live.hpp"
#include "calib/stereo_report.hpp"
#include "lcm_url.hpp"
#include "tars_time.h"

#include <opencv2/aruco/dictionary.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

namespace tars::calib
{

namespace
{

void stereo_usage(FILE *f)
{
    std::fprintf(
        f, "usage: tars-calib stereo --left GLOB --right GLOB --board CxR --square M --out DIR\n"
           "       tars-calib stereo --lcm URL [--views N] [--timeout S] --board CxR --square M\n"
           "                         --out DIR\n"
           "                         [--charuco MARKER_M] [--dictionary N] [--min-views N]\n"
           "                         [--drop-outliers] [--fix-intrinsics] [--k3]\n"
           "  Calibrates a stereo pair from photographs of a board. Images are paired by\n"
           "  sorted name; a pair is used when the board is found in both.\n"
           "  --lcm URL         take the pairs live from TARS_STEREO instead: a pair is kept\n"
           "                    when the board is steady in both eyes and improves the\n"
           "                    coverage (new image cells, or a new size/tilt); a progress\n"
           "                    bar shows coverage and views. Ends at --views N kept pairs\n"
           "                    (default 15) or on Ctrl+C, then calibrates them; the kept\n"
           "                    pairs are written too (DIR/left01.png, right01.png, ...).\n"
           "  --timeout S       live: wait at most S s for the first frame (default 30)\n"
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

std::atomic<bool> g_stop{false};

void on_stop(int)
{
    g_stop = true;
}

std::string mkdtemp_str(const std::string &tmpl)
{
    std::string t = tmpl;
    return ::mkdtemp(t.data()) ? t : "";
}

// The live form: collect, save the kept pairs where calibrate_stereo reads
// them, calibrate, and add the pairs to the outputs.
int live_stereo(StereoOptions o, LiveOptions lo, const std::string &out)
{
    std::string err, warn;
    if (!client::check_lcm_url(lo.url, 2 * 1280 * 720, &warn, &err)) {
        std::fprintf(stderr, "tars-calib: --lcm %s: %s\n", lo.url.c_str(), err.c_str());
        return 2;
    }
    if (!warn.empty())
        std::fprintf(stderr, "tars-calib: %s\n", warn.c_str());
    const bool tty = ::isatty(STDOUT_FILENO);
    int64_t last_print = 0;
    std::signal(SIGINT, on_stop);
    std::signal(SIGTERM, on_stop);
    std::printf("tars-calib: live from TARS_STEREO on %s: %s, until %d views or Ctrl+C\n",
                lo.url.c_str(), o.board.describe().c_str(), lo.target_views);
    std::fflush(stdout);
    std::vector<LivePair> kept;
    int rc = collect_live(lo, o.board, g_stop, &kept, &err, [&](const std::string &l, bool keep) {
        // A terminal gets one bar redrawn in place; a log or a pipe the kept
        // pairs, and the bar at most every 5 s.
        int64_t now = tars_mono_us();
        if (tty)
            std::printf("\r\033[Ktars-calib: %s%s", l.c_str(), keep ? "\n" : "");
        else if (keep || now - last_print > 5000000)
            std::printf("tars-calib: %s\n", l.c_str()), last_print = now;
        std::fflush(stdout);
    });
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (tty)
        std::printf("\n");
    if (rc) {
        std::fprintf(stderr, "tars-calib: %s; nothing written to %s\n", err.c_str(), out.c_str());
        return rc;
    }
    std::printf("tars-calib: live: %zu pairs kept%s\n", kept.size(),
                g_stop ? " (interrupted)" : "");
    if (int(kept.size()) < o.min_views) {
        std::fprintf(stderr,
                     "tars-calib: only %zu pairs kept, --min-views is %d: show the board in more "
                     "places and tilts; nothing written to %s\n",
                     kept.size(), o.min_views, out.c_str());
        return 1;
    }
    std::string dir = mkdtemp_str("/tmp/tars-calib-live-XXXXXX");
    if (dir.empty()) {
        std::fprintf(stderr, "tars-calib: /tmp: cannot create a directory for the kept pairs\n");
        return 1;
    }
    std::vector<std::pair<std::string, std::string>> views;
    for (size_t k = 0; k < kept.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            char name[32];
            std::snprintf(name, sizeof name, "%s%02zu.png", e ? "right" : "left", k + 1);
            std::vector<uchar> png;
            cv::imencode(".png", kept[k].grey[e], png);
            views.emplace_back(name, std::string(png.begin(), png.end()));
            cv::imwrite(dir + "/" + name, kept[k].grey[e]);
        }
    o.left_glob = dir + "/left*.png";
    o.right_glob = dir + "/right*.png";
    StereoResult r;
    rc = calibrate_stereo(o, &r, &err, [](const std::string &line) {
        std::printf("tars-calib: %s\n", line.c_str());
        std::fflush(stdout);
    });
    for (const auto &v : views)
        std::remove((dir + "/" + v.first).c_str());
    ::rmdir(dir.c_str());
    if (rc) {
        std::fprintf(stderr, "tars-calib: %s; nothing written to %s\n", err.c_str(), out.c_str());
        return rc;
    }
    if (!write_stereo_outputs(out, r, &err, views)) {
        std::fprintf(stderr, "tars-calib: %s\n", err.c_str());
        return 1;
    }
    std::printf("tars-calib: wrote %s/{left,right,stereo}.yaml, report.json, report.png and %zu "
                "pairs: RMS left %.4f right %.4f stereo %.4f px, baseline %.2f mm\n",
                out.c_str(), kept.size(), r.cam[0].rms, r.cam[1].rms, r.rms_stereo,
                r.baseline_m * 1e3);
    return 0;
}

} // namespace

int cmd_stereo(int argc, char **argv)
{
    StereoOptions o;
    LiveOptions lo;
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
                   a == "--dictionary" || a == "--lcm" || a == "--views" || a == "--timeout") {
            if (!take_value(argc, argv, i, &v))
                return 2;
            std::string e;
            if (a == "--left")
                o.left_glob = v;
            else if (a == "--right")
                o.right_glob = v;
            else if (a == "--out")
                out = v;
            else if (a == "--lcm")
                lo.url = v;
            else if (a == "--views") {
                if (!parse_int(a, v, 1, 1000, &lo.target_views))
                    return 2;
            } else if (a == "--timeout") {
                if (!parse_double(a, v, 1, 3600, &lo.timeout_s))
                    return 2;
            } else if (a == "--board") {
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
    const bool live = !lo.url.empty();
    if (live && (!o.left_glob.empty() || !o.right_glob.empty())) {
        std::fprintf(stderr, "tars-calib: stereo: --lcm takes the pairs live; it cannot be "
                             "combined with --left/--right\n");
        return 2;
    }
    const char *missing = !live && o.left_glob.empty()    ? "--left GLOB"
                          : !live && o.right_glob.empty() ? "--right GLOB"
                          : !have_board                   ? "--board CxR"
                          : !have_square                  ? "--square M"
                          : out.empty()                   ? "--out DIR"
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
    if (live)
        return live_stereo(o, lo, out);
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
