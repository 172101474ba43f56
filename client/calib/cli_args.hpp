// Small argument helpers shared by the tars-calib commands: each failure
// prints one line naming the option and returns false (exit 2).
#pragma once

#include <string>

namespace tars::calib
{

// argv[i] is an option needing a value: *out = argv[++i].
bool take_value(int argc, char **argv, int &i, std::string *out);
bool parse_int(const std::string &opt, const std::string &v, int lo, int hi, int *out);
bool parse_double(const std::string &opt, const std::string &v, double lo, double hi, double *out);

} // namespace tars::calib
