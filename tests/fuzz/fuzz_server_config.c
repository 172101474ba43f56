/* libFuzzer target for tars-server's configuration file (server/app/config;
 * make fuzz): server_config_load on top of the defaults, then the
 * whole-config check, as main() does before it opens any device.
 *
 * Properties (abort() on violation, so libFuzzer keeps the input):
 *  - no out-of-bounds access or UB (ASan/UBSan);
 *  - every string field stays NUL-terminated inside its buffer, and the key
 *    list within SERVER_KEYS_MAX;
 *  - a refusal says why (err is not empty);
 *  - a config that loads and passes the check has finite, non-negative
 *    numbers and a JPEG quality of 1..100. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "fuzz_file.h"

static void terminated(const char *s)
{
    if (memchr(s, 0, SERVER_SPEC_MAX) == NULL)
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    server_config_t c;
    char err[512] = "";
    server_config_defaults(&c);
    int rc = server_config_load(&c, fuzz_file(data, len), err, sizeof(err));
    if (memchr(err, 0, sizeof(err)) == NULL)
        abort();
    const char *s[] = {c.left, c.right, c.robot, c.master, c.master_calib, c.lcm};
    for (size_t i = 0; i < sizeof(s) / sizeof(s[0]); i++)
        terminated(s[i]);
    if (c.num_keys < 0 || c.num_keys > SERVER_KEYS_MAX)
        abort();
    for (int i = 0; i < c.num_keys; i++)
        terminated(c.keys[i]);
    if (rc != 0) {
        if (err[0] == '\0')
            abort();
        return 0;
    }
    err[0] = '\0';
    if (server_config_check(&c, err, sizeof(err)) != 0) {
        if (err[0] == '\0')
            abort();
        return 0;
    }
    if (c.width < 0 || c.height < 0 || c.fps < 0 || c.buffers < 0 || !isfinite(c.status_hz) ||
        c.status_hz < 0 || !isfinite(c.following_error_rad) || c.following_error_rad < 0 ||
        c.pair_tolerance_us < 0 || (c.jpeg && (c.jpeg_quality < 1 || c.jpeg_quality > 100)))
        abort();
    return 0;
}
