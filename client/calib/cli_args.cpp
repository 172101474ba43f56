#include "calib/cli_args.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace tars::calib
{

bool take_value(int argc, char **argv, int &i, std::string *out)
{
    if (i + 1 >= argc) {
        std::fprintf(stderr, "tars-calib: %s needs a value\n", argv[i]);
        return false;
    }
    *out = argv[++i];
    return true;
}

bool parse_int(const std::string &opt, const std::string &v, int lo, int hi, int *out)
{
    char *end = nullptr;
    errno = 0;
    long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end || errno || x < lo || x > hi) {
        std::fprintf(stderr, "tars-calib: %s '%s': want an integer %d..%d\n", opt.c_str(),
                     v.c_str(), lo, hi);
        return false;
    }
    *out = int(x);
    return true;
}

bool parse_double(const std::string &opt, const std::string &v, double lo, double hi, double *out)
{
    char *end = nullptr;
    errno = 0;
    double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || errno || !std::isfinite(x) || x < lo || x > hi) {
        std::fprintf(stderr, "tars-calib: %s '%s': want a number %g..%g\n", opt.c_str(), v.c_str(),
                     lo, hi);
        return false;
    }
    *out = x;
    return true;
}

} // namespace tars::calib
