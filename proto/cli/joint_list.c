/* Comma-separated joint lists in radians, degrees by explicit suffix. */
#include "joint_list.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int tars_joint_list_parse(const char *s, double *q, int n, char *err, size_t errlen)
{
    double v[64];
    int k = 0;
    if (n < 1 || n > 64) {
        snprintf(err, errlen, "cannot parse %d joint values", n);
        return -EINVAL;
    }
    if (strchr(s, ' ') && !strchr(s, ',')) {
        snprintf(err, errlen,
                 "'%s': joint lists are one comma-separated argument "
                 "(q1,q2,...), not spaces",
                 s);
        return -EINVAL;
    }
    const char *p = s;
    for (;;) {
        char *end;
        errno = 0;
        double x = strtod(p, &end);
        const char *tok_end = strchr(p, ',');
        size_t tok_len = tok_end ? (size_t)(tok_end - p) : strlen(p);
        if (end == p || errno || !isfinite(x)) {
            snprintf(err, errlen,
                     "'%s': q%d '%.*s' is not a finite number (want %d "
                     "comma-separated angles in rad, or with a deg suffix)",
                     s, k + 1, (int)tok_len, p, n);
            return -EINVAL;
        }
        if (!strncmp(end, "deg", 3)) {
            x *= M_PI / 180.0;
            end += 3;
        } else if (!strncmp(end, "rad", 3)) {
            end += 3;
        }
        if (*end != ',' && *end != '\0') {
            snprintf(err, errlen,
                     "'%s': q%d '%.*s': unknown unit (want rad, the default, "
                     "or deg)",
                     s, k + 1, (int)tok_len, p);
            return -EINVAL;
        }
        if (k == n) {
            snprintf(err, errlen, "'%s': more than %d joint angles", s, n);
            return -EINVAL;
        }
        v[k++] = x;
        if (*end == '\0')
            break;
        p = end + 1;
    }
    if (k != n) {
        snprintf(err, errlen, "'%s': %d joint angle%s, want %d", s, k, k == 1 ? "" : "s", n);
        return -EINVAL;
    }
    memcpy(q, v, sizeof(double) * (size_t)n);
    return 0;
}
