// The files of one `tars-calib stereo` run (left.yaml, right.yaml,
// stereo.yaml, report.json, report.png), written through an OutputDir.
#pragma once

#include "calib/stereo_calib.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace tars::calib
{

// Writes all five into out_dir, all or nothing.
bool write_stereo_outputs(const std::string &out_dir, const StereoResult &r, std::string *err);

std::string stereo_report_json(const StereoResult &r);

// report.png: per-view RMS bars (outliers red), the residual scatter of
// both cameras and, per camera, every view's board outline over the image
// area (coverage).
cv::Mat stereo_report_image(const StereoResult &r);

} // namespace tars::calib
