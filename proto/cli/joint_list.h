/* Joint lists on command lines (docs/conventions.md, "Command lines"): one
 * argument, comma-separated, radians; a value may carry an explicit unit,
 * "rad" or "deg" ("0,45deg,-180deg,0,0.785,0"). Shared by every tool, C and
 * C++, so no two tools read the same list differently. */
#ifndef TARS_CLI_JOINT_LIST_H
#define TARS_CLI_JOINT_LIST_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Parses exactly n values of s into q (radians). Returns 0, or -EINVAL with
 * a one-line reason in err naming the value at fault ("q3 'x' is not a
 * number..."); q is unchanged then. */
int tars_joint_list_parse(const char *s, double *q, int n, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
