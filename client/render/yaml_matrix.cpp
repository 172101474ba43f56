#include "render/yaml_matrix.hpp"
#include "yaml/yaml_budget.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace tars::render
{

namespace
{

// Calibration files hold ~50 values, a scene ~10 per object: 200,000 is a
// scene of 20,000 objects, and ~1 s of yaml-cpp on the target machine.
constexpr std::size_t kMaxValues = 200000;
constexpr int kMaxDepth = 32;

void set_err(std::string *err, const std::string &msg)
{
    if (err)
        *err = msg;
}

// A scalar node as a finite double. yaml-cpp maps ".nan"/".inf" to the IEEE
// values, so they pass as<double>() and must be rejected explicitly.
bool scalar_double(const YAML::Node &n, double *out)
{
    if (!n.IsScalar())
        return false;
    double v;
    try {
        v = n.as<double>();
    } catch (const YAML::Exception &) {
        return false;
    }
    if (!std::isfinite(v))
        return false;
    *out = v;
    return true;
}

// Checks that `key` names a present map entry; yaml-cpp's operator[] on a
// const node returns an undefined node for a missing key, never throws.
bool child(const YAML::Node &node, const std::string &key, YAML::Node *out, std::string *err)
{
    if (!node.IsMap()) {
        set_err(err, key + ": parent is not a YAML map");
        return false;
    }
    YAML::Node c = node[key];
    if (!c.IsDefined() || c.IsNull()) {
        set_err(err, key + ": missing field");
        return false;
    }
    *out = c;
    return true;
}

} // namespace

bool yaml_load_file(const std::string &path, YAML::Node *out, std::string *err)
{
    // Read it ourselves so that a missing file reports errno, not yaml-cpp's
    // generic "bad file"; bounded, and counted before yaml-cpp builds it
    // (yaml/yaml_budget.hpp: a huge file would take minutes and gigabytes).
    std::string text, why;
    if (yaml::read_bounded(path, yaml::kMaxFileBytes, &text, &why) != 0) {
        set_err(err, path + ": " + why);
        return false;
    }
    yaml::BudgetError be;
    if (!yaml::within_budget(text, kMaxValues, kMaxDepth, &be)) {
        set_err(err, path + ":" + std::to_string(be.line) + ": " + be.what);
        return false;
    }
    try {
        *out = YAML::Load(text);
    } catch (const YAML::Exception &e) {
        set_err(err, path + ": YAML parse error at line " + std::to_string(e.mark.line + 1) + ": " +
                         e.msg);
        return false;
    }
    if (!out->IsMap()) {
        set_err(err, path + ": top level is not a YAML map");
        return false;
    }
    return true;
}

bool yaml_matrix(const YAML::Node &node, const std::string &key, int want_rows, int want_cols,
                 std::vector<double> *data, std::string *err)
{
    YAML::Node m;
    if (!child(node, key, &m, err))
        return false;
    if (!m.IsMap()) {
        set_err(err, key + ": expected a map {rows, cols, data}");
        return false;
    }
    int rows = 0, cols = 0;
    std::string sub;
    if (!yaml_int(m, "rows", &rows, &sub) || !yaml_int(m, "cols", &cols, &sub)) {
        set_err(err, key + "." + sub);
        return false;
    }
    if ((want_rows > 0 && rows != want_rows) || (want_cols > 0 && cols != want_cols)) {
        set_err(err, key + ": is " + std::to_string(rows) + "x" + std::to_string(cols) +
                         ", expected " + std::to_string(want_rows) + "x" +
                         std::to_string(want_cols));
        return false;
    }
    if (!yaml_vector(m, "data", rows * cols, data, &sub)) {
        set_err(err, key + "." + sub);
        return false;
    }
    return true;
}

bool yaml_vector(const YAML::Node &node, const std::string &key, int want,
                 std::vector<double> *data, std::string *err)
{
    YAML::Node s;
    if (!child(node, key, &s, err))
        return false;
    if (!s.IsSequence()) {
        set_err(err, key + ": expected a sequence of numbers");
        return false;
    }
    if ((want >= 0 && static_cast<int>(s.size()) != want) || (want < 0 && s.size() == 0)) {
        set_err(err, key + ": has " + std::to_string(s.size()) + " numbers, expected " +
                         (want >= 0 ? std::to_string(want) : std::string("at least 1")));
        return false;
    }
    data->assign(s.size(), 0.0);
    for (size_t i = 0; i < s.size(); ++i) {
        if (!scalar_double(s[i], &(*data)[i])) {
            set_err(err, key + "[" + std::to_string(i) + "]: not a finite number");
            return false;
        }
    }
    return true;
}

bool yaml_double(const YAML::Node &node, const std::string &key, double *out, std::string *err)
{
    YAML::Node s;
    if (!child(node, key, &s, err))
        return false;
    if (!scalar_double(s, out)) {
        set_err(err, key + ": not a finite number");
        return false;
    }
    return true;
}

bool yaml_int(const YAML::Node &node, const std::string &key, int *out, std::string *err)
{
    YAML::Node s;
    if (!child(node, key, &s, err))
        return false;
    try {
        if (s.IsScalar()) {
            *out = s.as<int>();
            return true;
        }
    } catch (const YAML::Exception &) {
    }
    set_err(err, key + ": not an integer");
    return false;
}

bool yaml_string(const YAML::Node &node, const std::string &key, std::string *out, std::string *err)
{
    YAML::Node s;
    if (!child(node, key, &s, err))
        return false;
    if (!s.IsScalar()) {
        set_err(err, key + ": not a string");
        return false;
    }
    *out = s.Scalar();
    return true;
}

} // namespace tars::render
