// URDF robot descriptions (Debian liburdfdom): the serial chain from a base
// link to a tip link becomes a generic-chain RobotModel, or a DH model when
// the chain is PUMA-type (chain_to_dh.hpp). Format notes in docs/kinematics.md.
//
// urdfdom reports through console_bridge, which prints to stderr by default;
// library code must not print, so its messages are captured here and the
// first error becomes our one-line reason.
#include "kin/chain_to_dh.hpp"
#include "kin/robot_model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

namespace tars::kin
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr size_t kMaxUrdfBytes = 8u << 20; // 8 MiB: PUMA's is 4 KB, big arms ~1 MB
constexpr int kMaxUrdfDepth = 64;          // a URDF nests 4-5 elements deep
constexpr double kDefaultRadius = 0.05;    // m, when a link has no collision cylinder
// Continuous joints have no limits in URDF; the model needs finite ones.
// One turn each way keeps wrap_into_limits() meaningful and the arm drawable.
constexpr double kContinuousRange = 2 * kPi;

struct ParseError {
    std::string msg;
};

// Collects console_bridge messages during one parse. console_bridge's handler
// is process-global, hence the mutex around every parse.
class Capture : public console_bridge::OutputHandler
{
  public:
    void log(const std::string &text, console_bridge::LogLevel level, const char *, int) override
    {
        if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error.empty())
            first_error = text;
    }
    std::string first_error;
};
std::mutex g_console_mutex;

std::string one_line(std::string s)
{
    for (char &c : s)
        if (c == '\n' || c == '\r')
            c = ' ';
    while (!s.empty() && s.back() == ' ')
        s.pop_back();
    return s;
}

// Line (1-based) of the element <tag ... name="NAME" ...> in the text, or 0.
// urdfdom does not keep line numbers; this finds the element a message names.
int line_of(const std::string &text, const std::string &tag, const std::string &name)
{
    const std::string open = "<" + tag;
    for (size_t pos = text.find(open); pos != std::string::npos; pos = text.find(open, pos + 1)) {
        const char after = pos + open.size() < text.size() ? text[pos + open.size()] : '\0';
        if (!(after == ' ' || after == '\t' || after == '\n' || after == '\r'))
            continue;
        const size_t end = text.find('>', pos);
        if (end == std::string::npos)
            break;
        const std::string head = text.substr(pos, end - pos);
        for (const char *q : {"\"", "'"}) {
            const std::string pat = std::string("name=") + q + name + q;
            size_t at = head.find(pat);
            if (at != std::string::npos &&
                (at == 0 || std::isspace(static_cast<unsigned char>(head[at - 1])))) {
                int line = 1;
                for (size_t i = 0; i < pos; ++i)
                    line += text[i] == '\n';
                return line;
            }
        }
    }
    return 0;
}

Eigen::Isometry3d to_iso(const urdf::Pose &p)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    // urdfdom converts rpy to a quaternion (normalised); renormalise anyway
    // so the rotation is orthonormal to the last bit.
    Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
    T.linear() = q.normalized().toRotationMatrix();
    return T;
}

const char *type_name(int type)
{
    switch (type) {
    case urdf::Joint::REVOLUTE:
        return "revolute";
    case urdf::Joint::CONTINUOUS:
        return "continuous";
    case urdf::Joint::PRISMATIC:
        return "prismatic";
    case urdf::Joint::FLOATING:
        return "floating";
    case urdf::Joint::PLANAR:
        return "planar";
    case urdf::Joint::FIXED:
        return "fixed";
    default:
        return "unknown";
    }
}

// Largest collision-cylinder radius of a link, or 0 when it has none.
double cylinder_radius(const urdf::Link &link)
{
    double r = 0;
    for (const auto &c : link.collision_array) {
        if (!c || !c->geometry || c->geometry->type != urdf::Geometry::CYLINDER)
            continue;
        r = std::max(r, static_cast<const urdf::Cylinder &>(*c->geometry).radius);
    }
    return r;
}

class UrdfReader
{
  public:
    UrdfReader(const std::string &text, const std::string &source) : text_(text), source_(source) {}

    [[noreturn]] void fail(const char *tag, const std::string &name, const std::string &why) const
    {
        std::ostringstream os;
        os << source_;
        if (int line = tag ? line_of(text_, tag, name) : 0)
            os << ":" << line;
        os << ": " << why;
        throw ParseError{one_line(os.str())};
    }

    // Before any XML parser sees the text: a URDF is a few levels deep and
    // at most a few MB. TinyXML's time grows fast with nesting (issue 14:
    // 20,000 unclosed tags took 17 s to be refused, twice over with the
    // second parse for the line); a linear scan refuses that at once.
    void check_shape() const
    {
        if (text_.size() > kMaxUrdfBytes)
            throw ParseError{source_ + ": " + std::to_string(text_.size()) +
                             " bytes, more than a URDF's " + std::to_string(kMaxUrdfBytes)};
        check_utf8();
        int depth = 0, line = 1;
        for (size_t i = 0; i < text_.size(); ++i) {
            const char ch = text_[i];
            if (ch == '\n')
                ++line;
            if (ch != '<' || i + 1 >= text_.size())
                continue;
            const char next = text_[i + 1];
            if (next == '/') {
                --depth;
            } else if (next == '!' || next == '?') {
                // comment, CDATA, declaration: to its end, lines counted
                const char *end = text_.compare(i, 4, "<!--") == 0 ? "-->" : ">";
                size_t stop = text_.find(end, i + 2);
                if (stop == std::string::npos)
                    break;
                for (size_t k = i; k < stop; ++k)
                    line += text_[k] == '\n';
                i = stop;
            } else {
                size_t close = text_.find('>', i);
                if (close == std::string::npos)
                    break;
                for (size_t k = i; k < close; ++k)
                    line += text_[k] == '\n';
                if (text_[close - 1] != '/' && ++depth > kMaxUrdfDepth)
                    throw ParseError{source_ + ":" + std::to_string(line) +
                                     ": XML: elements nested deeper than " +
                                     std::to_string(kMaxUrdfDepth) + " (unclosed tags?)"};
                i = close;
            }
        }
    }

    // TinyXML (urdfdom's parser) steps over a UTF-8 character by the length
    // its first byte announces without looking at the bytes it skips, so a
    // lead byte near the end (0xF1: "4 bytes") steps over the terminating
    // NUL and it reads on past the text (ASan, found by fuzz_urdf in CI). A
    // URDF is UTF-8 XML: anything else is refused here, naming the byte.
    void check_utf8() const
    {
        const auto *b = reinterpret_cast<const unsigned char *>(text_.data());
        const size_t n = text_.size();
        int line = 1;
        for (size_t i = 0; i < n;) {
            const unsigned c = b[i];
            size_t len = c < 0x80                 ? 1
                         : c >= 0xC2 && c <= 0xDF ? 2
                         : c >= 0xE0 && c <= 0xEF ? 3
                         : c >= 0xF0 && c <= 0xF4 ? 4
                                                  : 0;
            bool ok = len > 0 && i + len <= n;
            for (size_t k = 1; ok && k < len; ++k)
                ok = (b[i + k] & 0xC0) == 0x80;
            // no overlong forms, no surrogates, nothing past U+10FFFF
            if (ok && len == 3)
                ok = !(c == 0xE0 && b[i + 1] < 0xA0) && !(c == 0xED && b[i + 1] > 0x9F);
            if (ok && len == 4)
                ok = !(c == 0xF0 && b[i + 1] < 0x90) && !(c == 0xF4 && b[i + 1] > 0x8F);
            if (!ok) {
                char hex[8];
                snprintf(hex, sizeof hex, "0x%02X", c);
                throw ParseError{source_ + ":" + std::to_string(line) + ": not UTF-8 text (byte " +
                                 hex + " at offset " + std::to_string(i) +
                                 "); a URDF is UTF-8 XML"};
            }
            line += c == '\n';
            i += len;
        }
    }

    // urdfdom links each parent to its children with owning pointers before
    // it looks for the root, so a joint whose child is its own parent, or
    // joints that close a loop, leave a reference cycle it never frees (found
    // by fuzz_urdf). A URDF is a tree: refuse a loop or a second parent here,
    // naming the joint, before urdfdom builds anything.
    void check_tree(const TiXmlDocument &doc) const
    {
        const TiXmlElement *robot = doc.Error() ? nullptr : doc.FirstChildElement("robot");
        if (!robot)
            return; // parse() reports the XML error with its line
        std::map<std::string, std::pair<std::string, std::string>>
            parent_of; // child -> (parent, joint)
        for (const TiXmlElement *j = robot->FirstChildElement("joint"); j;
             j = j->NextSiblingElement("joint")) {
            const char *jn = j->Attribute("name");
            const TiXmlElement *pe = j->FirstChildElement("parent");
            const TiXmlElement *ce = j->FirstChildElement("child");
            const char *pl = pe ? pe->Attribute("link") : nullptr;
            const char *cl = ce ? ce->Attribute("link") : nullptr;
            if (!jn || !pl || !cl)
                continue; // urdfdom names what is missing
            if (std::string(pl) == cl)
                fail("joint", jn,
                     "joint '" + std::string(jn) + "': parent and child are both link '" + cl +
                         "'");
            auto [it, fresh] =
                parent_of.emplace(cl, std::make_pair(std::string(pl), std::string(jn)));
            if (!fresh)
                fail("joint", jn,
                     "joint '" + std::string(jn) + "': link '" + cl +
                         "' already has a parent joint '" + it->second.second + "'");
        }
        // Every link has at most one parent now: a walk up from each link
        // either ends at a root or comes back, which is a loop.
        for (const auto &start : parent_of) {
            std::string link = start.first;
            for (size_t steps = 0; steps <= parent_of.size(); ++steps) {
                auto up = parent_of.find(link);
                if (up == parent_of.end())
                    break;
                link = up->second.first;
                if (link == start.first)
                    fail("joint", start.second.second,
                         "joint '" + start.second.second +
                             "': the joints close a loop through link '" + link +
                             "' (a URDF is a tree)");
            }
        }
    }

    urdf::ModelInterfaceSharedPtr parse() const
    {
        check_shape();
        // One TinyXML parse (urdfdom's own XML parser) for the tree check
        // and, if urdfdom refuses the file, for the row it does not keep.
        TiXmlDocument doc;
        doc.Parse(text_.c_str());
        check_tree(doc);
        std::lock_guard<std::mutex> lock(g_console_mutex);
        Capture cap;
        console_bridge::useOutputHandler(&cap);
        urdf::ModelInterfaceSharedPtr model;
        try {
            model = urdf::parseURDF(text_);
        } catch (const std::exception &e) {
            // urdfdom throws from a few attribute parsers (bad numbers).
            if (cap.first_error.empty())
                cap.first_error = e.what();
        }
        console_bridge::restorePreviousOutputHandler();
        if (!model) {
            // urdfdom drops TinyXML's row: the parse above has it.
            if (doc.Error())
                throw ParseError{one_line(source_ + ":" + std::to_string(doc.ErrorRow()) +
                                          ": XML: " + doc.ErrorDesc())};
            const std::string why = cap.first_error.empty() ? "not a valid URDF" : cap.first_error;
            // urdfdom names elements as "joint [x]" / "link [x]": find the line.
            std::ostringstream os;
            os << source_;
            std::string lower = why;
            for (char &c : lower)
                c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            for (const char *tag : {"joint", "link"}) {
                const size_t at = lower.find(std::string(tag) + " [");
                const size_t end = at == std::string::npos ? at : why.find(']', at);
                if (end == std::string::npos)
                    continue;
                const size_t from = at + std::char_traits<char>::length(tag) + 2;
                if (int line = line_of(text_, tag, why.substr(from, end - from))) {
                    os << ":" << line;
                    break;
                }
            }
            os << ": URDF: " << why;
            throw ParseError{one_line(os.str())};
        }
        return model;
    }

    // The joints from base_link down to tip_link, in order.
    std::vector<urdf::JointConstSharedPtr> path(const urdf::ModelInterface &m, std::string base,
                                                std::string tip) const
    {
        if (base.empty())
            base = m.getRoot()->name;
        urdf::LinkConstSharedPtr base_link = m.getLink(base);
        if (!base_link)
            fail(nullptr, "", "base_link '" + base + "': no such link");
        if (tip.empty()) {
            // Follow the only child until a leaf; a second child is ambiguous.
            urdf::LinkConstSharedPtr l = base_link;
            while (!l->child_links.empty()) {
                if (l->child_links.size() > 1) {
                    std::string kids;
                    for (const auto &c : l->child_links)
                        kids += (kids.empty() ? "" : ", ") + c->name;
                    fail("link", l->name,
                         "link '" + l->name + "' branches (children " + kids +
                             "): the chain is not serial; choose tip_link (YAML wrapper, see "
                             "docs/kinematics.md)");
                }
                l = l->child_links[0];
            }
            tip = l->name;
        }
        urdf::LinkConstSharedPtr tip_link = m.getLink(tip);
        if (!tip_link)
            fail(nullptr, "", "tip_link '" + tip + "': no such link");
        std::vector<urdf::JointConstSharedPtr> rev;
        for (urdf::LinkConstSharedPtr l = tip_link; l->name != base;) {
            if (!l->parent_joint)
                fail("link", tip, "tip_link '" + tip + "' is not below base_link '" + base + "'");
            rev.push_back(l->parent_joint);
            l = m.getLink(l->parent_joint->parent_link_name);
            if (!l)
                fail("joint", rev.back()->name,
                     "joint '" + rev.back()->name + "': parent link missing");
        }
        return {rev.rbegin(), rev.rend()};
    }

    RobotDescription describe(const urdf::ModelInterface &m, const UrdfOptions &opt) const
    {
        const auto joints = path(m, opt.base_link, opt.tip_link);
        RobotDescription d;
        d.kind = ModelKind::kChain;
        d.name = opt.name.empty() ? m.getName() : opt.name;
        int n = 0;
        std::string names;
        for (const auto &j : joints) {
            if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::CONTINUOUS &&
                j->type != urdf::Joint::FIXED)
                fail("joint", j->name,
                     "joint '" + j->name + "' is " + type_name(j->type) +
                         ": not supported (only revolute, continuous and fixed)");
            if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
                names += (names.empty() ? "" : ", ") + j->name;
                ++n;
            }
        }
        if (n != kJoints)
            fail(nullptr, "",
                 "chain " + (opt.base_link.empty() ? m.getRoot()->name : opt.base_link) + " -> " +
                     (joints.empty() ? std::string("(itself)") : joints.back()->child_link_name) +
                     " has " + std::to_string(n) + " revolute joints (" + names +
                     "), need exactly 6");

        // Fixed transforms accumulate into the next moving joint's origin.
        Eigen::Isometry3d acc = Eigen::Isometry3d::Identity();
        int i = -1;
        for (const auto &j : joints) {
            const Eigen::Isometry3d T = to_iso(j->parent_to_joint_origin_transform);
            if (j->type == urdf::Joint::FIXED) {
                acc = acc * T;
                if (i >= 0 && d.link_radius[static_cast<size_t>(i)] == 0)
                    if (auto l = m.getLink(j->child_link_name))
                        d.link_radius[static_cast<size_t>(i)] = cylinder_radius(*l);
                continue;
            }
            ++i;
            const auto k = static_cast<size_t>(i);
            ChainJoint &cj = d.chain[k];
            cj.origin = acc * T;
            acc.setIdentity();
            const Eigen::Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
            if (!axis.allFinite() || axis.norm() < 1e-9)
                fail("joint", j->name, "joint '" + j->name + "': axis is zero");
            cj.axis = axis.normalized();
            d.joint_names[k] = j->name;

            JointLimits &lim = d.limits[k];
            if (j->type == urdf::Joint::CONTINUOUS) {
                lim.min = -kContinuousRange;
                lim.max = kContinuousRange;
            } else {
                if (!j->limits)
                    fail("joint", j->name, "joint '" + j->name + "': <limit> missing");
                lim.min = j->limits->lower;
                lim.max = j->limits->upper;
                if (!(lim.min < lim.max))
                    fail("joint", j->name, "joint '" + j->name + "': limit lower must be < upper");
            }
            lim.vel_max = j->limits ? j->limits->velocity : 0.0;
            if (!(lim.vel_max > 0) || !std::isfinite(lim.vel_max))
                fail("joint", j->name,
                     "joint '" + j->name + "': limit velocity must be > 0 (rad/s)");
            lim.acc_max = opt.acc_max[k] > 0 ? opt.acc_max[k] : kDefaultAccFactor * lim.vel_max;

            auto child = m.getLink(j->child_link_name);
            d.link_radius[k] = child ? cylinder_radius(*child) : 0.0;
        }
        // The fixed tail (joint 6's child link -> tip link) is folded into
        // joint 6 so that frame 6 is the tip link: origin * Rot(a, q) * T =
        // (origin * T) * (T^-1 Rot(a, q) T), a rotation about the line
        // through T^-1 * 0 with direction R_T^T a.
        ChainJoint &last = d.chain[kJoints - 1];
        last.origin = last.origin * acc;
        last.point = acc.inverse(Eigen::Isometry) * last.point;
        last.axis = acc.linear().transpose() * last.axis;
        for (size_t k = 0; k < kJoints; ++k) {
            if (opt.radius[k] > 0)
                d.link_radius[k] = opt.radius[k];
            if (!(d.link_radius[k] > 0))
                d.link_radius[k] = kDefaultRadius;
        }
        if (opt.base) {
            d.T_base_0 = *opt.base;
            d.has_base_transform = true;
        }
        if (opt.tool) {
            d.T_flange_tool = *opt.tool;
            d.has_tool_transform = true;
        }
        if (opt.gripper)
            d.gripper = *opt.gripper;
        return d;
    }

  private:
    const std::string &text_;
    const std::string &source_;
};

} // namespace

std::optional<RobotModel> load_robot_urdf(const std::string &text, const std::string &source,
                                          const UrdfOptions &opt, std::string *err)
{
    try {
        UrdfReader rd(text, source);
        const urdf::ModelInterfaceSharedPtr model = rd.parse();
        const RobotDescription d = rd.describe(*model, opt);
        std::string why;
        auto chain = RobotModel::create(d, &why);
        if (!chain) {
            if (err)
                *err = source + ": " + why;
            return std::nullopt;
        }
        // A PUMA-type chain gets the closed-form inverse through its DH form,
        // but only when that form reproduces the chain (checked inside).
        if (auto dh = puma_dh_equivalent(*chain))
            return dh;
        return chain;
    } catch (const ParseError &e) {
        if (err)
            *err = e.msg;
    } catch (const std::exception &e) {
        if (err)
            *err = one_line(source + ": URDF: " + e.what());
    }
    return std::nullopt;
}

} // namespace tars::kin
