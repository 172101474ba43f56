// Plan file parser; see plan_file.hpp. yaml-cpp throws: every exception is
// caught here and turned into a one-line error (docs/conventions.md).
#include "plan_file.hpp"
#include "yaml/yaml_budget.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace tars::plan
{
namespace
{

struct ParseError {
    std::string msg;
};

struct Waypoint {
    double q[PLAN_JOINTS];
    double t;
    bool has_gripper;
    double gripper;
};

class Reader
{
  public:
    explicit Reader(std::string path) : path_(std::move(path)) {}

    [[noreturn]] void fail(const YAML::Node &n, const std::string &field,
                           const std::string &what) const
    {
        std::ostringstream o;
        o << path_;
        if (n.IsDefined() && n.Mark().line >= 0)
            o << ":" << n.Mark().line + 1;
        o << ": " << field << ": " << what;
        throw ParseError{o.str()};
    }

    // Every key must be in `allowed`, once. yaml-cpp keeps duplicates
    // silently, which would let a typo'd second `t:` win unnoticed.
    void only_keys(const YAML::Node &map, const std::string &field,
                   const std::set<std::string> &allowed) const
    {
        if (!map.IsMap())
            fail(map, field.empty() ? "top level" : field, "must be a mapping");
        std::set<std::string> seen;
        for (const auto &kv : map) {
            const std::string key = kv.first.Scalar();
            const std::string f = field.empty() ? key : field + "." + key;
            if (!allowed.count(key))
                fail(kv.first, f, "unknown key");
            if (!seen.insert(key).second)
                fail(kv.first, f, "duplicate key");
        }
    }

    const YAML::Node require(const YAML::Node &map, const char *key, const std::string &field) const
    {
        const YAML::Node n = map[key];
        if (!n.IsDefined() || n.IsNull())
            fail(map, field, "missing");
        return n;
    }

    // A YAML number: plain scalars only ("1.5", ".nan", ".inf" are numbers
    // and reach the validator, which rejects non-finite values with the
    // same reason the server gives); quoted strings and "yes" are not.
    double number(const YAML::Node &n, const std::string &field) const
    {
        if (!n.IsScalar() || n.Tag() == "!")
            fail(n, field, "must be a number");
        const std::string &s = n.Scalar();
        static const std::set<std::string> special = {".nan", ".NaN",  ".NAN",  ".inf",  ".Inf",
                                                      ".INF", "-.inf", "-.Inf", "-.INF", "+.inf"};
        if (special.count(s))
            return n.as<double>();
        char *end = nullptr;
        double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end != '\0' || std::isnan(v))
            fail(n, field, "'" + s + "' is not a number");
        if (std::isinf(v))
            fail(n, field, "'" + s + "' is out of range");
        return v;
    }

    std::string string(const YAML::Node &n, const std::string &field) const
    {
        if (!n.IsScalar())
            fail(n, field, "must be a string");
        return n.Scalar();
    }

    const std::string &path() const
    {
        return path_;
    }

  private:
    std::string path_;
};

plan_t *parse(const Reader &rd, const YAML::Node &root)
{
    rd.only_keys(root, "", {"robot", "plan_id", "waypoints"});
    const std::string robot = rd.string(rd.require(root, "robot", "robot"), "robot");
    if (robot.size() > PLAN_ROBOT_MAX)
        rd.fail(root["robot"], "robot", "longer than 63 characters");
    long long plan_id = 0;
    if (root["plan_id"].IsDefined()) {
        const YAML::Node n = root["plan_id"];
        double v = rd.number(n, "plan_id");
        if (!(v >= 0 && v <= 9.007199254740992e15) || v != std::floor(v))
            rd.fail(n, "plan_id", "must be a non-negative integer");
        plan_id = static_cast<long long>(v);
    }
    const YAML::Node wps = rd.require(root, "waypoints", "waypoints");
    if (!wps.IsSequence())
        rd.fail(wps, "waypoints", "must be a list of {q: [...], t: ..., gripper: ...}");

    std::vector<Waypoint> pts;
    for (std::size_t i = 0; i < wps.size(); ++i) {
        const YAML::Node w = wps[i];
        const std::string f = "waypoints[" + std::to_string(i) + "]";
        rd.only_keys(w, f, {"q", "t", "gripper"});
        Waypoint p{};
        const YAML::Node q = rd.require(w, "q", f + ".q");
        if (!q.IsSequence() || q.size() != PLAN_JOINTS)
            rd.fail(q, f + ".q", "must be a list of 6 joint angles (rad)");
        for (std::size_t j = 0; j < PLAN_JOINTS; ++j)
            p.q[j] = rd.number(q[j], f + ".q[" + std::to_string(j) + "]");
        p.t = rd.number(rd.require(w, "t", f + ".t"), f + ".t");
        if (w["gripper"].IsDefined()) {
            p.has_gripper = true;
            p.gripper = rd.number(w["gripper"], f + ".gripper");
        }
        pts.push_back(p);
    }
    if (pts.size() > 1000000)
        rd.fail(wps, "waypoints", "too many");
    plan_t *plan = plan_create(PLAN_JOINTS, static_cast<int>(pts.size()));
    if (!plan)
        throw ParseError{rd.path() + ": out of memory"};
    plan->plan_id = plan_id;
    std::snprintf(plan->robot, sizeof plan->robot, "%s", robot.c_str());
    // An omitted gripper repeats the previous waypoint's; the first defaults
    // to closed (0), because closing never drops a part the arm holds.
    double grip = 0.0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
        if (pts[k].has_gripper)
            grip = pts[k].gripper;
        plan->t[k] = pts[k].t;
        plan->gripper[k] = grip;
        for (int j = 0; j < PLAN_JOINTS; ++j)
            plan_q(plan, static_cast<int>(k))[j] = pts[k].q[j];
    }
    return plan;
}

// A first pass over the file's parse events, with no document built: counts
// the items of the top-level `waypoints` sequence and stops at the server's
// limit (issue 14: 200,000 waypoints took 4.8 s and 1 GB before the
// validator said TOO_MANY_POINTS). It also counts every value against the
// file's budget (yaml/yaml_budget.hpp), in the same pass: yaml-cpp's scanner
// holds a flow sequence's tokens until it ends, so one waypoint with 10^6
// values must be stopped while it is read, not after.
class WaypointCounter : public YAML::EventHandler
{
  public:
    WaypointCounter(long limit, std::size_t max_values, int max_depth)
        : limit_(limit), budget_(max_values, max_depth)
    {
    }
    struct TooMany {
        YAML::Mark mark;
    };
    void OnDocumentStart(const YAML::Mark &) override {}
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark &m, YAML::anchor_t) override
    {
        value(m);
    }
    void OnAlias(const YAML::Mark &m, YAML::anchor_t) override
    {
        value(m);
    }
    void OnScalar(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                  const std::string &v) override
    {
        // A scalar at depth 1 in the top-level map is a key when no key is pending.
        if (depth_ == 1 && !key_pending_) {
            key_pending_ = true;
            waypoints_key_ = v == "waypoints";
            return;
        }
        value(m);
    }
    void OnSequenceStart(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                         YAML::EmitterStyle::value) override
    {
        open(m, true);
    }
    void OnSequenceEnd() override
    {
        close();
    }
    void OnMapStart(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                    YAML::EmitterStyle::value) override
    {
        open(m, false);
    }
    void OnMapEnd() override
    {
        close();
    }

  private:
    void value(const YAML::Mark &m)
    {
        budget_.OnNull(m, 0);
        if (depth_ == 1)
            key_pending_ = false;
        else if (in_waypoints_ && depth_ == 2 && ++count_ > limit_)
            throw TooMany{m};
    }
    void open(const YAML::Mark &m, bool seq)
    {
        budget_.OnMapStart(m, "", 0, YAML::EmitterStyle::Default);
        if (depth_ == 1) { // the value of a top-level key
            in_waypoints_ = seq && waypoints_key_;
            key_pending_ = false;
        } else if (in_waypoints_ && depth_ == 2 && ++count_ > limit_) {
            throw TooMany{m};
        }
        depth_++;
    }
    void close()
    {
        budget_.OnMapEnd();
        if (--depth_ == 1)
            in_waypoints_ = false;
    }
    long limit_, count_ = 0;
    yaml::NodeBudget budget_;
    int depth_ = 0;
    bool key_pending_ = false, waypoints_key_ = false, in_waypoints_ = false;
};

} // namespace

plan_t *load_plan_file(const std::string &path, std::string *err)
{
    std::string text, why;
    const int rc = yaml::read_bounded(path, yaml::kMaxFileBytes, &text, &why);
    if (rc != 0) {
        *err = path + (rc > 0 ? ": cannot open: " : ": ") + why;
        return nullptr;
    }
    Reader rd(path);
    try {
        plan_rules_t rules;
        plan_rules_default(&rules);
        try {
            // Few waypoints can still hold a million values (one q of 10^6
            // numbers: 50 s and 480 MB in yaml-cpp before the loader said
            // no). A waypoint is at most 14 values; the rest a handful.
            const std::size_t max_values = 16 * (static_cast<std::size_t>(rules.max_points) + 64);
            yaml::BudgetError be;
            if (!yaml::flow_within_budget(text, max_values, &be)) {
                *err = path + ":" + std::to_string(be.line) + ": " + be.what +
                       " (a plan file has 6 joint values, t and gripper per waypoint)";
                return nullptr;
            }
            std::istringstream in(text);
            WaypointCounter count(rules.max_points, max_values, 8);
            YAML::Parser scan(in);
            // One document, the one YAML::Load reads; a loop here never
            // ended on a file starting with ',' (yaml_budget.hpp says why).
            scan.HandleNextDocument(count);
        } catch (const WaypointCounter::TooMany &t) {
            *err = path + ":" + std::to_string(t.mark.line + 1) + ": waypoints: more than " +
                   std::to_string(rules.max_points) + " (TOO_MANY_POINTS; refused while reading)";
            return nullptr;
        } catch (const yaml::NodeBudget::Exceeded &x) {
            *err = path + ":" + std::to_string(x.mark.line + 1) + ": " + x.what +
                   " (a plan file has 6 joint values, t and gripper per waypoint)";
            return nullptr;
        }
        YAML::Node root = YAML::Load(text);
        if (!root.IsDefined() || root.IsNull()) {
            *err = path + ": empty file";
            return nullptr;
        }
        return parse(rd, root);
    } catch (const ParseError &e) {
        *err = e.msg;
    } catch (const YAML::Exception &e) {
        std::ostringstream o;
        o << path;
        if (e.mark.line >= 0)
            o << ":" << e.mark.line + 1;
        o << ": " << e.msg;
        *err = o.str();
    }
    return nullptr;
}

} // namespace tars::plan
