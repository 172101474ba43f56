/* Checked parsing for flags and config values (C and C++). Numbers: the whole
 * string must be one number inside [lo, hi]; nothing is clamped or
 * truncated. 0, or -EINVAL (the caller's message names the flag or key and
 * its range). Header-only. */
#ifndef TARS_PARSE_H
#define TARS_PARSE_H

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static inline int tars_parse_int(const char *s, long lo, long hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end != '\0' || v < lo || v > hi)
        return -EINVAL;
    *out = (int)v;
    return 0;
}

static inline int tars_parse_double(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end != '\0' || !isfinite(v) || v < lo || v > hi)
        return -EINVAL;
    *out = v;
    return 0;
}

/* Strips leading and trailing white space in place (config lines). */
static inline char *tars_trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

#endif
