/* The multicast route check behind tars_lcm_route_check (host_check.h).
 *
 * Without a route for the group, LCM's udpm transport fails inside
 * lcm_create (IP_ADD_MEMBERSHIP gets ENODEV) and every tool could only say
 * "cannot create". The kernel answers the real question directly: connect()
 * a UDP socket to the group (no packet is sent) and either it has no route
 * (ENETUNREACH) or it has one. Which interface that route leaves by comes
 * from the main table (/proc/net/route, longest prefix; connect's source
 * address is 0.0.0.0 for a multicast route over lo, so it cannot tell),
 * and SIOCGIFFLAGS gives its UP and MULTICAST flags. */
#include "host_check.h"

#include <arpa/inet.h>
#include <errno.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#define DEFAULT_URL "udpm://239.255.76.67:7667"

/* "udpm://A.B.C.D:PORT?opts" -> group and port; 1 if udpm, 0 if another
 * scheme, -1 if udpm without a usable group. */
static int parse_udpm(const char *url, struct in_addr *group, int *port)
{
    const char *p = strstr(url, "://");
    if (!p)
        return strncmp(url, "udpm", 4) == 0 && url[4] == '\0' ? -1 : 0;
    if ((size_t)(p - url) != 4 || strncmp(url, "udpm", 4))
        return 0;
    p += 3;
    char host[64];
    size_t n = strcspn(p, ":?");
    if (n == 0 || n >= sizeof host)
        return -1;
    memcpy(host, p, n);
    host[n] = '\0';
    if (inet_pton(AF_INET, host, group) != 1)
        return -1;
    *port = p[n] == ':' ? atoi(p + n + 1) : 7667;
    return 1;
}

/* The first interface that is up, not loopback, with MULTICAST: the one to
 * name for a two-PC setup ("eth0" when there is none). */
static void lan_interface(const struct ifaddrs *ifs, char *name, size_t len)
{
    snprintf(name, len, "eth0");
    for (const struct ifaddrs *i = ifs; i; i = i->ifa_next) {
        if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET)
            continue;
        unsigned f = i->ifa_flags;
        if ((f & IFF_UP) && (f & IFF_MULTICAST) && !(f & IFF_LOOPBACK)) {
            snprintf(name, len, "%s", i->ifa_name);
            return;
        }
    }
}

/* Flags of loopback, to say whether "ip link set lo multicast on" is also needed. */
static unsigned lo_flags(const struct ifaddrs *ifs)
{
    for (const struct ifaddrs *i = ifs; i; i = i->ifa_next)
        if (i->ifa_flags & IFF_LOOPBACK)
            return i->ifa_flags;
    return 0;
}

/* The interface of the main table's longest-prefix route to group (lowest
 * metric among equals); 0, or -ENOENT. /proc/net/route has hex addresses in
 * network byte order. */
static int route_interface(struct in_addr group, char *name, size_t len)
{
    FILE *f = fopen("/proc/net/route", "r");
    if (!f)
        return -ENOENT;
    char line[256], ifn[IF_NAMESIZE + 1];
    int best_len = -1;
    unsigned best_metric = 0;
    if (!fgets(line, sizeof line, f)) /* header */
        line[0] = '\0';
    while (fgets(line, sizeof line, f)) {
        unsigned dst, gw, flags, refcnt, use, metric, mask;
        if (sscanf(line, "%16s %x %x %x %u %u %u %x", ifn, &dst, &gw, &flags, &refcnt, &use,
                   &metric, &mask) != 8 ||
            !(flags & 1u /* RTF_UP */))
            continue;
        if ((group.s_addr & mask) != dst)
            continue;
        int plen = __builtin_popcount(mask);
        if (plen > best_len || (plen == best_len && metric < best_metric)) {
            best_len = plen;
            best_metric = metric;
            snprintf(name, len, "%s", ifn);
        }
    }
    fclose(f);
    return best_len >= 0 ? 0 : -ENOENT;
}

int tars_lcm_route_check(const char *url, char *err, size_t errlen)
{
    if (!url || !url[0]) {
        url = getenv("LCM_DEFAULT_URL");
        if (!url || !url[0])
            url = DEFAULT_URL;
    }
    struct in_addr group;
    int port = 0;
    int kind = parse_udpm(url, &group, &port);
    if (kind == 0)
        return 0; /* memq://, file://, udp://: no multicast route involved */
    if (kind < 0) {
        snprintf(err, errlen,
                 "LCM URL '%s': no multicast group address (want "
                 "udpm://239.255.76.67:7667?ttl=0)",
                 url);
        return -EINVAL;
    }
    char gs[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &group, gs, sizeof gs);
    if ((ntohl(group.s_addr) >> 28) != 0xE) {
        snprintf(err, errlen, "LCM URL '%s': %s is not a multicast address (224.0.0.0/4)", url, gs);
        return -EINVAL;
    }
    struct ifaddrs *ifs = NULL;
    if (getifaddrs(&ifs) < 0)
        ifs = NULL;
    char lan[IF_NAMESIZE + 1];
    lan_interface(ifs, lan, sizeof lan);
    unsigned lof = lo_flags(ifs);
    int rc = 0;
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        rc = 0; /* cannot check: let LCM say what it says */
        goto out;
    }
    struct sockaddr_in to = {
        .sin_family = AF_INET, .sin_port = htons((uint16_t)port), .sin_addr = group};
    if (connect(fd, (struct sockaddr *)&to, sizeof to) < 0) {
        int e = errno;
        if (e == ENETUNREACH || e == EHOSTUNREACH) {
            /* lo down (a fresh namespace, a broken boot): the kernel drops
             * routes over a down link and refuses to add one ("Device for
             * nexthop is not up"), so the link comes up first. */
            const char *lo_fix = (lof & IFF_UP) && (lof & IFF_MULTICAST) ? ""
                                 : (lof & IFF_UP) ? "sudo ip link set lo multicast on && "
                                 : (lof & IFF_MULTICAST)
                                     ? "sudo ip link set lo up && "
                                     : "sudo ip link set lo up multicast on && ";
            snprintf(err, errlen,
                     "LCM URL '%s': no route to the multicast group %s, so LCM cannot join "
                     "it. Fix, on one machine: %ssudo ip route add 224.0.0.0/4 dev lo; "
                     "between two PCs: sudo ip route add 224.0.0.0/4 dev %s "
                     "(docs/bring-up.md)",
                     url, gs, lo_fix, lan);
            rc = -ENETUNREACH;
        }
        goto out;
    }
    char ifn[IF_NAMESIZE + 1];
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    if (route_interface(group, ifn, sizeof ifn) < 0)
        goto out; /* policy routing or no procfs: the kernel found a route; trust it */
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%.15s", ifn);
    if (ioctl(fd, SIOCGIFFLAGS, &ifr) < 0)
        goto out;
    if (!(ifr.ifr_flags & IFF_UP)) {
        snprintf(err, errlen,
                 "LCM URL '%s': the route to %s leaves by %s, which is down. "
                 "Fix: sudo ip link set %s up",
                 url, gs, ifn, ifn);
        rc = -ENETDOWN;
    } else if (!(ifr.ifr_flags & IFF_MULTICAST)) {
        snprintf(err, errlen,
                 "LCM URL '%s': the route to %s leaves by %s, which has no "
                 "MULTICAST flag. Fix: sudo ip link set %s multicast on",
                 url, gs, ifn, ifn);
        rc = -ENETDOWN;
    }
out:
    if (fd >= 0)
        close(fd);
    if (ifs)
        freeifaddrs(ifs);
    return rc;
}
