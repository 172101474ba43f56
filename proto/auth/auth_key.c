/* Key files: load with ownership/permission checks, save atomically at 0600.
 * Format (docs/safety.md, "Key files"), hex text so a key can be inspected
 * and copied between hosts without binary mangling:
 *
 *   # comment lines and blank lines are ignored
 *   id 1
 *   key 64 hex digits
 */
#include "auth.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <stdarg.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define KEY_FILE_MAX 4096 /* a real key file is ~100 bytes; anything big is not one */

static int fail(char *err, size_t errlen, int rc, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static int fail(char *err, size_t errlen, int rc, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return rc;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    c = tolower(c);
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    return -1;
}

/* Parses the text of a key file. Strict: exactly one id line and one key
 * line, nothing else but comments. */
static int parse_key_text(const char *path, char *text, auth_key_t *out, char *err, size_t errlen)
{
    bool have_id = false, have_key = false;
    int lineno = 0;
    char where[PATH_MAX + 32];

    for (char *line = text, *next; line; line = next) {
        next = strchr(line, '\n');
        if (next)
            *next++ = '\0';
        lineno++;
        size_t n = strlen(line);
        while (n && (line[n - 1] == '\r' || line[n - 1] == ' ' || line[n - 1] == '\t'))
            line[--n] = '\0';
        while (*line == ' ' || *line == '\t')
            line++;
        if (*line == '\0' || *line == '#')
            continue;
        snprintf(where, sizeof where, "%s:%d", path, lineno);
        if (strncmp(line, "id ", 3) == 0) {
            char *end;
            errno = 0;
            long id = strtol(line + 3, &end, 10);
            if (have_id || errno || *end || end == line + 3 || id < 0 || id > INT32_MAX)
                return fail(err, errlen, -EINVAL, "key file %s: %s", where,
                            have_id ? "duplicate 'id' line"
                                    : "'id' must be an integer 0..2147483647");
            out->id = (int32_t)id;
            have_id = true;
        } else if (strncmp(line, "key ", 4) == 0) {
            const char *h = line + 4;
            while (*h == ' ')
                h++;
            if (have_key)
                return fail(err, errlen, -EINVAL, "key file %s: %s", where, "duplicate 'key' line");
            if (strlen(h) != 2 * AUTH_KEY_BYTES)
                return fail(err, errlen, -EINVAL, "key file %s: %s", where,
                            "'key' must be exactly 64 hex digits (32 bytes)");
            for (int i = 0; i < AUTH_KEY_BYTES; i++) {
                int hi = hexval((unsigned char)h[2 * i]), lo = hexval((unsigned char)h[2 * i + 1]);
                if (hi < 0 || lo < 0)
                    return fail(err, errlen, -EINVAL, "key file %s: %s", where,
                                "'key' has a non-hex digit");
                out->bytes[i] = (uint8_t)(hi << 4 | lo);
            }
            have_key = true;
        } else {
            return fail(err, errlen, -EINVAL, "key file %s: %s", where,
                        "unknown line (expected 'id N' or 'key HEX')");
        }
    }
    if (!have_id || !have_key)
        return fail(err, errlen, -EINVAL, "key file %s: %s", path,
                    !have_id ? "missing 'id' line" : "missing 'key' line");
    return 0;
}

int tars_key_load(const char *path, auth_key_t *out, char *err, size_t errlen)
{
    char text[KEY_FILE_MAX + 1];
    struct stat st;
    int rc;

    if (!path || !out)
        return -EINVAL;
    /* O_NOFOLLOW: the checks below must be about the file we read, not a
     * symlink's target somebody can swap; fstat on the open fd avoids the
     * stat-then-open race. O_NONBLOCK: opening a FIFO would otherwise wait
     * for a writer, and the server would hang at start instead of saying
     * "not a regular file" (it changes nothing for a regular file). */
    int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    if (fd < 0) {
        rc = -errno;
        return fail(err, errlen, rc, "key file %s: %s", path, strerror(-rc));
    }
    if (fstat(fd, &st) < 0) {
        rc = -errno;
        fail(err, errlen, rc, "key file %s: fstat: %s", path, strerror(-rc));
        goto out;
    }
    if (!S_ISREG(st.st_mode)) {
        rc = fail(err, errlen, -EINVAL, "key file %s: %s", path, "not a regular file");
        goto out;
    }
    if (st.st_uid != geteuid()) {
        char detail[96];
        snprintf(detail, sizeof detail, "owned by uid %u, not by this user (uid %u)",
                 (unsigned)st.st_uid, (unsigned)geteuid());
        rc = fail(err, errlen, -EPERM, "key file %s: %s", path, detail);
        goto out;
    }
    if (st.st_mode & (S_IRWXG | S_IRWXO)) {
        if (err && errlen)
            snprintf(err, errlen,
                     "key file %s: mode %04o lets group/others access the key; run: chmod 600 %s",
                     path, (unsigned)(st.st_mode & 07777), path);
        rc = -EPERM;
        goto out;
    }
    if (st.st_size > KEY_FILE_MAX) {
        rc = fail(err, errlen, -EINVAL, "key file %s: %s", path, "too large to be a key file");
        goto out;
    }
    size_t got = 0;
    for (;;) {
        ssize_t r = read(fd, text + got, KEY_FILE_MAX + 1 - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            rc = -errno;
            fail(err, errlen, rc, "key file %s: read: %s", path, strerror(-rc));
            goto out;
        }
        if (r == 0)
            break;
        got += (size_t)r;
        if (got > KEY_FILE_MAX) {
            rc = fail(err, errlen, -EINVAL, "key file %s: %s", path, "too large to be a key file");
            goto out;
        }
    }
    text[got] = '\0';
    if (memchr(text, '\0', got)) {
        rc = fail(err, errlen, -EINVAL, "key file %s: %s", path,
                  "binary content (expected the text format 'id N' / 'key HEX')");
        goto out;
    }
    rc = parse_key_text(path, text, out, err, errlen);
out:
    sodium_memzero(text, sizeof text);
    if (rc < 0)
        sodium_memzero(out, sizeof *out);
    close(fd);
    return rc;
}

static int write_all(int fd, const char *p, size_t n)
{
    while (n) {
        ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            return -errno;
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int tars_key_save(const char *path, const auth_key_t *key, bool overwrite, char *err, size_t errlen)
{
    char tmp[PATH_MAX], dir[PATH_MAX], text[160];
    int rc = 0, fd = -1;

    if (!path || !key || strlen(path) + 16 >= sizeof tmp)
        return -EINVAL;
    snprintf(dir, sizeof dir, "%s", path);
    snprintf(tmp, sizeof tmp, "%s/.tars-key.XXXXXX", dirname(dir));
    /* mkstemp creates the file 0600: the key is never on disk with a wider mode. */
    fd = mkstemp(tmp);
    if (fd < 0) {
        rc = -errno;
        return fail(err, errlen, rc, "key file %s: cannot create a temp file: %s", path,
                    strerror(-rc));
    }
    int n = snprintf(text, sizeof text,
                     "# TARS shared key (HMAC-SHA256); keep mode 0600\nid %d\nkey ", (int)key->id);
    for (int i = 0; i < AUTH_KEY_BYTES; i++)
        n += snprintf(text + n, sizeof text - (size_t)n, "%02x", key->bytes[i]);
    n += snprintf(text + n, sizeof text - (size_t)n, "\n");
    rc = write_all(fd, text, (size_t)n);
    sodium_memzero(text, sizeof text);
    if (rc == 0 && fchmod(fd, 0600) < 0)
        rc = -errno;
    if (rc == 0 && fsync(fd) < 0)
        rc = -errno;
    if (close(fd) < 0 && rc == 0)
        rc = -errno;
    if (rc < 0) {
        fail(err, errlen, rc, "key file %s: write: %s", path, strerror(-rc));
        goto drop_tmp;
    }
    if (overwrite) {
        if (rename(tmp, path) < 0) {
            rc = -errno;
            fail(err, errlen, rc, "key file %s: rename: %s", path, strerror(-rc));
            goto drop_tmp;
        }
        return 0;
    }
    /* link() fails with EEXIST atomically, where a stat-then-rename check
     * could overwrite a file created in between. */
    if (link(tmp, path) < 0) {
        rc = -errno;
        if (rc == -EEXIST)
            fail(err, errlen, rc, "key file %s: %s", path,
                 "exists; refusing to overwrite (use --force)");
        else
            fail(err, errlen, rc, "key file %s: link: %s", path, strerror(-rc));
    }
drop_tmp:
    unlink(tmp);
    return rc;
}

int tars_key_generate(int32_t id, auth_key_t *out)
{
    if (!out || id < 0)
        return -EINVAL;
    if (sodium_init() < 0)
        return -EIO;
    out->id = id;
    randombytes_buf(out->bytes, sizeof out->bytes);
    return 0;
}

void tars_key_wipe(auth_key_t *key)
{
    if (key)
        sodium_memzero(key, sizeof *key);
}
