/* What a host must be set up with before TARS can run on it, checked where a
 * person needs the answer: the multicast route LCM's udpm transport needs,
 * and the group that grants access to a device node. Plain C (the server)
 * and usable from C++ (client, tars-plan, tars-status); it never prints:
 * callers prefix the one-line text with their tool's name. Shared so every
 * tool says the same thing and names the same fix (docs/bring-up.md). */
#ifndef TARS_HOST_CHECK_H
#define TARS_HOST_CHECK_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Before lcm_create(url): for a udpm:// URL (NULL or "" = LCM's default,
 * $LCM_DEFAULT_URL or udpm://239.255.76.67:7667), checks that the kernel
 * has a route for the group and that the interface it leaves by is up and
 * has the MULTICAST flag. Returns 0 when it has (or the URL is not udpm),
 * -ENETUNREACH (no route), -ENETDOWN (interface down or without MULTICAST)
 * or -EINVAL (no group in the URL), with a one-line reason in err that
 * names what is missing and the exact command that fixes it. */
int tars_lcm_route_check(const char *url, char *err, size_t errlen);

/* The text for a failed open() of a device node: strerror(err), and for
 * EACCES/EPERM also the group to join, read from the node's group owner
 * (or `group` when the node's group is root, e.g. before a udev rule is
 * installed): "Permission denied (join group 'video': sudo usermod -aG
 * video $USER, then log in again)". Returns buf. */
const char *tars_open_error(const char *path, int err, const char *group, char *buf, size_t buflen);

#ifdef __cplusplus
}
#endif

#endif
