// The files of one `tars-calib stereo` run (left.yaml, right.yaml,
// stereo.yaml, report.json, report.png), written through an OutputDir.
#pragma once

#include "calib/stereo_calib.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <utility>
#include <vector>

namespace tars::calib
{

// Writes all five into out_dir, all or nothing.
// extra: further files (name, contents) written with them, e.g. the pairs
// a live run kept.
bool write_stereo_outputs(const std::string &out_dir, const StereoResult &r, std::string *err,
                          const std::vector<std::pair<std::string, std::string>> &extra = {});

std::string stereo_report_json(const StereoResult &r);

// report.png: per-view RMS bars (outliers red), the residual scatter of
// both cameras and, per camera, every view's board outline over the image
// area (coverage).
cv::Mat stereo_report_image(const StereoResult &r);

} // namespace tars::calib
