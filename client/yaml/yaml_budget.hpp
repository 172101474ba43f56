// Bounds on a YAML file before yaml-cpp builds a document from it, shared by
// every client loader (camera_info, poses, scenes, robot files, plans).
//
// Why: yaml-cpp builds a node of a few hundred bytes for every value, at
// ~10 µs each on the 2-core target machine, so a 5 MB plan whose one
// waypoint has 10^6 joint values took 50 s and 480 MB before the loader
// refused it (issue 14, found while fuzzing the loaders). The first pass
// below only counts parse events, builds nothing, and stops at the first
// value past the budget.
//
//   std::string text, why;
//   tars::yaml::BudgetError be;
//   if (tars::yaml::read_bounded(path, tars::yaml::kMaxFileBytes, &text, &why) != 0)
//       fail(path + ": " + why);                      // "No such file or directory"
//   if (!tars::yaml::within_budget(text, 4096, 16, &be))
//       fail(path + ":" + std::to_string(be.line) + ": " + be.what); // "f.yaml:7: more than 4096
//       values"
//   YAML::Node root = YAML::Load(text);
#pragma once

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <string>

#include "tars_file.h"

namespace tars::yaml
{

// No TARS YAML file comes near this (the largest, a 10,000-waypoint plan,
// is ~1 MB); it also stops a FIFO or a device named as a file.
constexpr std::size_t kMaxFileBytes = 16u << 20;

// Reads at most max_bytes of path into *text. 0; or the errno of a file
// that cannot be opened, with *why its strerror() text; or -1 with *why
// "larger than N bytes", "read error" or, for a FIFO, tty or directory
// named as the file, "a FIFO, not a regular file" (tars_file.h: such a
// name must not hang the loader).
inline int read_bounded(const std::string &path, std::size_t max_bytes, std::string *text,
                        std::string *why)
{
    const char *open_why = "";
    const int fd = tars_open_regular(path.c_str(), &open_why);
    if (fd < 0) {
        *why = open_why;
        return fd == -EINVAL ? -1 : -fd;
    }
    std::string buf;
    char chunk[65536];
    for (;;) {
        const ssize_t n = ::read(fd, chunk, sizeof chunk);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            *why = std::string("read error: ") + std::strerror(errno);
            ::close(fd);
            return -1;
        }
        if (n == 0)
            break;
        buf.append(chunk, static_cast<std::size_t>(n));
        if (buf.size() > max_bytes) {
            *why = "larger than " + std::to_string(max_bytes) + " bytes";
            ::close(fd);
            return -1;
        }
    }
    ::close(fd);
    *text = std::move(buf);
    return 0;
}

// Counts every scalar, null, alias and collection; throws at the first one
// past the budget or the first collection nested deeper than max_depth.
class NodeBudget : public YAML::EventHandler
{
  public:
    struct Exceeded {
        YAML::Mark mark;
        std::string what;
    };
    NodeBudget(std::size_t max_nodes, int max_depth) : max_nodes_(max_nodes), max_depth_(max_depth)
    {
    }
    void OnDocumentStart(const YAML::Mark &) override {}
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark &m, YAML::anchor_t) override
    {
        node(m);
    }
    void OnAlias(const YAML::Mark &m, YAML::anchor_t) override
    {
        node(m);
    }
    void OnScalar(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                  const std::string &) override
    {
        node(m);
    }
    void OnSequenceStart(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                         YAML::EmitterStyle::value) override
    {
        open(m);
    }
    void OnSequenceEnd() override
    {
        depth_--;
    }
    void OnMapStart(const YAML::Mark &m, const std::string &, YAML::anchor_t,
                    YAML::EmitterStyle::value) override
    {
        open(m);
    }
    void OnMapEnd() override
    {
        depth_--;
    }

  private:
    void node(const YAML::Mark &m)
    {
        if (++nodes_ > max_nodes_)
            throw Exceeded{m, "more than " + std::to_string(max_nodes_) + " values"};
    }
    void open(const YAML::Mark &m)
    {
        node(m);
        if (++depth_ > max_depth_)
            throw Exceeded{m, "nested deeper than " + std::to_string(max_depth_) + " levels"};
    }
    std::size_t max_nodes_, nodes_ = 0;
    int max_depth_, depth_ = 0;
};

// Where and why a text is over its budget.
struct BudgetError {
    int line = 0;     // 1-based
    std::string what; // "more than 4096 values", "nested deeper than 16 levels"
};

// True when the first document of text (the one YAML::Load builds) stays
// within the budget; false with *e
// filled at the first value past it. A syntax error ends the count and
// returns true: the loader then reports it as it always has.
// The lexical half of within_budget(): the values of each outermost flow
// collection, counted by their separators (for a caller that runs its own
// event pass, as the plan loader does).
inline bool flow_within_budget(const std::string &text, std::size_t max_nodes, BudgetError *e)
{
    // yaml-cpp scans a whole outermost flow collection ([a, b, ...] or
    // {k: v, ...}) before it reports its first event (280 MB and 3.6 s for
    // 10^6 values), so the items of each are first counted by their
    // separators, outside comments, in one linear pass: a comma or an
    // opening bracket per value at most. Block collections stream.
    std::size_t flow = 0;
    int line = 1, depth = 0;
    bool comment = false;
    for (std::size_t i = 0; i < text.size(); i++) {
        const char c = text[i];
        if (c == '\n') {
            line++, comment = false;
        } else if (comment) {
        } else if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t')) {
            comment = true;
        } else if (c == ']' || c == '}') {
            if (depth > 0 && --depth == 0)
                flow = 0;
        } else if (c == ',' || c == '[' || c == '{') {
            depth += c != ',';
            if (depth > 0 && ++flow > max_nodes) {
                e->line = line;
                e->what = "more than " + std::to_string(max_nodes) + " values";
                return false;
            }
        }
    }
    return true;
}

inline bool within_budget(const std::string &text, std::size_t max_nodes, int max_depth,
                          BudgetError *e)
{
    if (!flow_within_budget(text, max_nodes, e))
        return false;
    std::istringstream in(text);
    NodeBudget budget(max_nodes, max_depth);
    try {
        // The first document only: it is the one YAML::Load builds. And never
        // in a loop: on a text that starts with ',' yaml-cpp 0.7's
        // HandleNextDocument returns true forever without consuming a byte
        // (found by fuzz_scene; it hung tars-plan's waypoint count).
        YAML::Parser scan(in);
        scan.HandleNextDocument(budget);
    } catch (const NodeBudget::Exceeded &x) {
        e->line = x.mark.line + 1;
        e->what = x.what;
        return false;
    } catch (const YAML::Exception &) {
    }
    return true;
}

} // namespace tars::yaml
