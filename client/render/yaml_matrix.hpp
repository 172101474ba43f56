// Small helpers for reading ROS/OpenCV-style matrices ({rows, cols, data})
// out of yaml-cpp nodes with validation. Every failure yields a message that
// names the field (the caller prefixes the file name). These helpers never
// throw: yaml-cpp's exceptions are caught here, at the module border.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace tars::render
{

// Loads a YAML file. False + "PATH: reason" when missing/unreadable/malformed.
bool yaml_load_file(const std::string &path, YAML::Node *out, std::string *err);

// node[key] must be a {rows, cols, data} map with exactly rows*cols finite
// numbers in `data` (row-major). When want_rows/want_cols are > 0 they are
// enforced. Error text: "FIELD: reason" (FIELD is `key`, e.g. camera_matrix).
bool yaml_matrix(const YAML::Node &node, const std::string &key, int want_rows, int want_cols,
                 std::vector<double> *data, std::string *err);

// node[key] must be a sequence of exactly `want` finite numbers (want < 0:
// any length >= 1).
bool yaml_vector(const YAML::Node &node, const std::string &key, int want,
                 std::vector<double> *data, std::string *err);

// A finite scalar number / a positive integer / a string field.
bool yaml_double(const YAML::Node &node, const std::string &key, double *out, std::string *err);
bool yaml_int(const YAML::Node &node, const std::string &key, int *out, std::string *err);
bool yaml_string(const YAML::Node &node, const std::string &key, std::string *out,
                 std::string *err);

} // namespace tars::render
