/* Calibration file parser and counts -> angle conversion.
 *
 * The format is plain `key = value` lines (comments start with '#'), chosen
 * over YAML because the server is C11 and a dozen numbers per joint do not
 * justify a new dependency; every value is checked and every error names
 * file, line and field, which is what an operator fixing a file needs. */
#include "master_calib.h"

#include "puma560.h"

#include "tars_file.h"
#include "tars_parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void master_calib_default(master_calib_t *c)
{
    /* The slave arm's ranges: DESIGN.md's table, typed once in puma560.h. */
    const tars_puma560_joint_t *t = tars_puma560_joints();
    memset(c, 0, sizeof(*c));
    c->num_joints = MASTER_CALIB_JOINTS;
    for (int i = 0; i < MASTER_CALIB_JOINTS; i++) {
        c->joint[i].counts_per_rev = 16384;
        c->joint[i].zero = 0;
        c->joint[i].direction = 1;
        c->joint[i].min_rad = t[i].min_deg * DEG;
        c->joint[i].max_rad = t[i].max_deg * DEG;
        c->joint[i].wrap = false;
    }
    c->max_step_rad = 5 * DEG;
    c->max_seq_gap = 2;
    c->timeout_ms = 10;
}

double master_counts_to_rad(const master_joint_calib_t *j, int32_t counts)
{
    int64_t d = (int64_t)counts - j->zero;
    if (!j->wrap)
        return j->direction * 2 * M_PI * (double)d / j->counts_per_rev;
    d %= j->counts_per_rev;
    double a = j->direction * 2 * M_PI * (double)d / j->counts_per_rev;
    /* Pick the turn that puts the angle in [centre - pi, centre + pi): with
     * max - min <= 2 pi every valid pose has exactly one representation. */
    double centre = 0.5 * (j->min_rad + j->max_rad);
    double r = a - centre;
    r -= 2 * M_PI * floor((r + M_PI) / (2 * M_PI));
    return centre + r;
}

bool master_angle_in_range(const master_joint_calib_t *j, double rad)
{
    /* A hair of tolerance so a joint calibrated exactly at its stop is not a fault. */
    return rad >= j->min_rad - 1e-9 && rad <= j->max_rad + 1e-9;
}

int master_calib_validate(const master_calib_t *c, char *err, size_t errlen)
{
    if (c->num_joints != MASTER_CALIB_JOINTS) {
        snprintf(err, errlen, "num_joints: must be %d, not %d", MASTER_CALIB_JOINTS, c->num_joints);
        return -EINVAL;
    }
    for (int i = 0; i < c->num_joints; i++) {
        const master_joint_calib_t *j = &c->joint[i];
        const char *bad = NULL, *why = NULL;
        if (j->counts_per_rev <= 0)
            bad = "counts_per_rev", why = "must be > 0";
        else if (j->direction != 1 && j->direction != -1)
            bad = "direction", why = "must be 1 or -1";
        else if (!isfinite(j->min_rad) || !isfinite(j->max_rad) || j->min_rad >= j->max_rad)
            bad = "min_deg", why = "must be below max_deg";
        else if (j->wrap && j->max_rad - j->min_rad > 2 * M_PI + 1e-9)
            bad = "wrap", why = "a single-turn encoder cannot cover a range over 360 deg";
        if (bad) {
            snprintf(err, errlen, "joint%d.%s: %s", i + 1, bad, why);
            return -EINVAL;
        }
    }
    if (!(c->max_step_rad > 0) || !isfinite(c->max_step_rad)) {
        snprintf(err, errlen, "max_step_deg: must be > 0");
        return -EINVAL;
    }
    if (c->max_seq_gap < 0 || c->max_seq_gap > 1000) {
        snprintf(err, errlen, "max_seq_gap: must be 0..1000, not %d", c->max_seq_gap);
        return -EINVAL;
    }
    if (c->timeout_ms < 1 || c->timeout_ms > 10000) {
        snprintf(err, errlen, "timeout_ms: must be 1..10000, not %d", c->timeout_ms);
        return -EINVAL;
    }
    return 0;
}

static bool parse_double(const char *v, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    if (errno || end == v || *end || !isfinite(d))
        return false;
    *out = d;
    return true;
}

static bool parse_int(const char *v, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long l = strtol(v, &end, 10);
    if (errno || end == v || *end || l < lo || l > hi)
        return false;
    *out = l;
    return true;
}

/* Applies one key to c. Returns NULL, or the reason the value is bad. */
static const char *apply(master_calib_t *c, const char *key, const char *val, bool *known)
{
    long l;
    double d;
    *known = true;
    if (strcmp(key, "num_joints") == 0)
        return parse_int(val, 0, 64, &l) ? (c->num_joints = (int)l, NULL) : "not an integer";
    if (strcmp(key, "max_step_deg") == 0)
        return parse_double(val, &d) ? (c->max_step_rad = d * DEG, NULL) : "not a number";
    if (strcmp(key, "max_seq_gap") == 0)
        return parse_int(val, -1000000, 1000000, &l) ? (c->max_seq_gap = (int)l, NULL)
                                                     : "not an integer";
    if (strcmp(key, "timeout_ms") == 0)
        return parse_int(val, -1000000, 1000000, &l) ? (c->timeout_ms = (int)l, NULL)
                                                     : "not an integer";
    int idx, n = 0;
    char field[32];
    if (sscanf(key, "joint%d.%31s%n", &idx, field, &n) != 2 || key[n] != '\0') {
        *known = false;
        return NULL;
    }
    if (idx < 1 || idx > MASTER_CALIB_JOINTS) {
        *known = false;
        return NULL;
    }
    master_joint_calib_t *j = &c->joint[idx - 1];
    if (strcmp(field, "counts_per_rev") == 0)
        return parse_int(val, INT32_MIN, INT32_MAX, &l) ? (j->counts_per_rev = (int32_t)l, NULL)
                                                        : "not a 32-bit integer";
    if (strcmp(field, "zero") == 0)
        return parse_int(val, INT32_MIN, INT32_MAX, &l) ? (j->zero = (int32_t)l, NULL)
                                                        : "not a 32-bit integer";
    if (strcmp(field, "direction") == 0)
        return parse_int(val, -1000, 1000, &l) ? (j->direction = (int)l, NULL) : "not an integer";
    if (strcmp(field, "min_deg") == 0)
        return parse_double(val, &d) ? (j->min_rad = d * DEG, NULL) : "not a number";
    if (strcmp(field, "max_deg") == 0)
        return parse_double(val, &d) ? (j->max_rad = d * DEG, NULL) : "not a number";
    if (strcmp(field, "wrap") == 0) {
        if (strcmp(val, "true") == 0)
            j->wrap = true;
        else if (strcmp(val, "false") == 0)
            j->wrap = false;
        else
            return "must be true or false";
        return NULL;
    }
    *known = false;
    return NULL;
}

/* Which line set each validated field, so a validation error can point at
 * the line to fix rather than only at the field. */
typedef struct {
    char key[48];
    int line;
} seen_t;

int master_calib_load(const char *path, master_calib_t *c, char *err, size_t errlen)
{
    const char *open_why = "";
    FILE *f = tars_fopen_regular(path, &open_why);
    if (!f) {
        int e = errno;
        snprintf(err, errlen, "%s: open: %s", path, open_why);
        return -e;
    }
    master_calib_default(c);
    seen_t seen[128];
    int nseen = 0, lineno = 0, rc = 0;
    char line[512];
    while (fgets(line, sizeof(line), f)) {
        lineno++;
        if (!strchr(line, '\n') && !feof(f)) {
            snprintf(err, errlen, "%s:%d: line longer than %zu bytes", path, lineno,
                     sizeof(line) - 2);
            rc = -EINVAL;
            goto out;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        char *s = tars_trim(line);
        if (!*s)
            continue;
        char *eq = strchr(s, '=');
        if (!eq) {
            snprintf(err, errlen, "%s:%d: expected 'key = value', got '%s'", path, lineno, s);
            rc = -EINVAL;
            goto out;
        }
        *eq = '\0';
        char *key = tars_trim(s), *val = tars_trim(eq + 1);
        for (int i = 0; i < nseen; i++)
            if (strcmp(seen[i].key, key) == 0) {
                snprintf(err, errlen, "%s:%d: %s: set twice (first on line %d)", path, lineno, key,
                         seen[i].line);
                rc = -EINVAL;
                goto out;
            }
        bool known;
        const char *why = apply(c, key, val, &known);
        if (!known) {
            snprintf(err, errlen, "%s:%d: %s: unknown key", path, lineno, key);
            rc = -EINVAL;
            goto out;
        }
        if (why) {
            snprintf(err, errlen, "%s:%d: %s: %s: '%s'", path, lineno, key, why, val);
            rc = -EINVAL;
            goto out;
        }
        if (nseen < (int)(sizeof(seen) / sizeof(seen[0]))) {
            snprintf(seen[nseen].key, sizeof(seen[nseen].key), "%s", key);
            seen[nseen++].line = lineno;
        }
    }
    char why[200];
    if (master_calib_validate(c, why, sizeof(why)) != 0) {
        /* Point at the line that set the offending field, if the file did. */
        int at = 0;
        for (int i = 0; i < nseen; i++)
            if (strncmp(why, seen[i].key, strlen(seen[i].key)) == 0 &&
                why[strlen(seen[i].key)] == ':')
                at = seen[i].line;
        if (at)
            snprintf(err, errlen, "%s:%d: %s", path, at, why);
        else
            snprintf(err, errlen, "%s: %s", path, why);
        rc = -EINVAL;
    }
out:
    fclose(f);
    return rc;
}
