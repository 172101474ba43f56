// Histogram and CDF of each stage, one row per stage, as a PNG (OpenCV).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace tars::latency
{

bool write_stage_plot(const std::string &path,
                      const std::map<std::string, std::vector<double>> &stages, std::string *err);

} // namespace tars::latency
