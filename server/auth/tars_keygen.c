/* tars-keygen: writes a fresh shared key file (docs/safety.md, "Key files"). */
#include "auth.h"

#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void usage(FILE *f)
{
    fprintf(f, "usage: tars-keygen [--id N] [--force] --out FILE\n"
               "  Writes a new random 32-byte HMAC-SHA256 key for signing TARS plans and\n"
               "  commands, as text ('id N' and 'key <64 hex>'), mode 0600, atomically.\n"
               "  Copy the same file to the server and to each client (keep it 0600).\n"
               "  --id N     key id, 0..2147483647 (default 1); the server holds keys by id\n"
               "  --out FILE where to write; an existing FILE is refused unless --force;\n"
               "             missing directories are created with mode 0700 (~/.tars)\n"
               "  --force    replace an existing FILE\n"
               "  -h, --help this text\n");
}

/* mkdir -p of FILE's directory, each new level 0700: a key's directory is
 * as private as the key (the usual place, ~/.tars, rarely exists yet). */
static int make_parents(const char *file, char *err, size_t errlen)
{
    char dir[4096];
    if (snprintf(dir, sizeof dir, "%s", file) >= (int)sizeof dir)
        return snprintf(err, errlen, "%.300s: path too long", file), -ENAMETOOLONG;
    char *slash = strrchr(dir, '/');
    if (!slash || slash == dir)
        return 0;
    *slash = '\0';
    for (char *p = dir + 1;; p++) {
        if (*p != '/' && *p != '\0')
            continue;
        char c = *p;
        *p = '\0';
        if (mkdir(dir, 0700) < 0 && errno != EEXIST) {
            int e = errno;
            snprintf(err, errlen, "cannot create directory %.300s: %s", dir, strerror(e));
            return -e;
        }
        if (!(*p = c))
            return 0;
    }
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"id", required_argument, NULL, 'i'},
        {"out", required_argument, NULL, 'o'},
        {"force", no_argument, NULL, 'f'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    long id = 1;
    const char *out = NULL;
    bool force = false;
    int c;
    argv[0] = (char *)"tars-keygen"; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'i': {
            char *end;
            errno = 0;
            id = strtol(optarg, &end, 10);
            if (errno || *end || end == optarg || id < 0 || id > INT32_MAX) {
                fprintf(stderr, "tars-keygen: --id: '%s' is not an integer 0..2147483647\n",
                        optarg);
                return 2;
            }
            break;
        }
        case 'o':
            out = optarg;
            break;
        case 'f':
            force = true;
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "tars-keygen: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }
    if (!out) {
        fprintf(stderr, "tars-keygen: --out FILE is required\n");
        usage(stderr);
        return 2;
    }
    auth_key_t key;
    if (tars_key_generate((int32_t)id, &key) < 0) {
        fprintf(stderr, "tars-keygen: cannot initialise libsodium's random source\n");
        return 1;
    }
    char err[512];
    if (make_parents(out, err, sizeof err) < 0) {
        fprintf(stderr, "tars-keygen: --out %s: %s\n", out, err);
        tars_key_wipe(&key);
        return 1;
    }
    int rc = tars_key_save(out, &key, force, err, sizeof err);
    tars_key_wipe(&key);
    if (rc < 0) {
        fprintf(stderr, "tars-keygen: %s\n", err);
        return 1;
    }
    printf("tars-keygen: wrote key id %ld to %s (mode 0600)\n", id, out);
    return 0;
}
