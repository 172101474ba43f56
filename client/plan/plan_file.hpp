// Plan files (YAML, docs/safety.md "Plan files") -> the server's C plan_t,
// so that tars-plan validates with exactly the server's code.
//
//   std::string err;
//   plan_t *p = tars::plan::load_plan_file("pick.yaml", &err);   // nullptr: err is
//   ...                                                            // "pick.yaml:7: waypoints[2].q:
//   ..." plan_destroy(p);
#pragma once

#include <string>

#include "plan.h" // C, with its own extern "C" guard

namespace tars::plan
{

// Strict: unknown keys, duplicate keys, wrong types and missing fields are
// errors naming file:line and the field. Returns nullptr with *err set.
plan_t *load_plan_file(const std::string &path, std::string *err);

} // namespace tars::plan
