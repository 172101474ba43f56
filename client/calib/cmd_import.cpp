// tars-calib import opencv|kalibr (calib_import.hpp).
#include "calib/cmd.hpp"

#include "calib/calib_import.hpp"
#include "calib/cli_args.hpp"

#include <cstdio>
#include <string>
#include <vector>

namespace tars::calib
{

int cmd_import(int argc, char **argv)
{
    auto usage = [](FILE *f) {
        std::fprintf(
            f,
            "usage: tars-calib import opencv INTRINSICS.yml EXTRINSICS.yml --size WxH --out DIR\n"
            "       tars-calib import kalibr CAMCHAIN.yaml --out DIR\n"
            "  Converts OpenCV stereo_calib output (YAML or XML; M1 D1 M2 D2, R T and, when\n"
            "  present, R1 R2 P1 P2) or a Kalibr camchain (cam0/cam1, pinhole + radtan,\n"
            "  cam1.T_cn_cnm1) into DIR/left.yaml, right.yaml (ROS camera_info) and\n"
            "  stereo.yaml (T_right_left). stereo_calib's files hold no image size: --size.\n"
            "  Exit: 0 done, 1 unreadable/unsupported file (named), 2 usage.\n");
    };
    if (argc < 1) {
        usage(stderr);
        return 2;
    }
    std::string kind = argv[0], out, v;
    if (kind == "-h" || kind == "--help") {
        usage(stdout);
        return 0;
    }
    std::vector<std::string> files;
    int w = 0, h = 0;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            usage(stdout);
            return 0;
        } else if (a == "--out") {
            if (!take_value(argc, argv, i, &out))
                return 2;
        } else if (a == "--size") {
            if (!take_value(argc, argv, i, &v))
                return 2;
            char x = 0, extra = 0;
            if (std::sscanf(v.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 ||
                h < 1 || w > 16384 || h > 16384) {
                std::fprintf(stderr, "tars-calib: --size '%s': want WxH, e.g. 640x480\n",
                             v.c_str());
                return 2;
            }
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "tars-calib: import: unknown option '%s'\n", a.c_str());
            return 2;
        } else {
            files.push_back(a);
        }
    }
    if (out.empty()) {
        std::fprintf(stderr, "tars-calib: import: --out DIR is required\n");
        return 2;
    }
    ImportedStereo s;
    std::string err;
    bool ok;
    if (kind == "opencv") {
        if (files.size() != 2 || w == 0) {
            std::fprintf(stderr, "tars-calib: import opencv: want INTRINSICS.yml EXTRINSICS.yml "
                                 "--size WxH\n");
            return 2;
        }
        ok = import_opencv_stereo(files[0], files[1], w, h, &s, &err);
    } else if (kind == "kalibr") {
        if (files.size() != 1) {
            std::fprintf(stderr, "tars-calib: import kalibr: want one CAMCHAIN.yaml\n");
            return 2;
        }
        ok = import_kalibr_camchain(files[0], &s, &err);
    } else {
        std::fprintf(stderr, "tars-calib: import: '%s' is not opencv or kalibr\n", kind.c_str());
        return 2;
    }
    if (!ok || !write_imported(out, s, &err)) {
        std::fprintf(stderr, "tars-calib: %s; nothing written to %s\n", err.c_str(), out.c_str());
        return 1;
    }
    std::printf("tars-calib: wrote %s/left.yaml, right.yaml, stereo.yaml from %s\n", out.c_str(),
                s.source.c_str());
    return 0;
}

} // namespace tars::calib
