#include "lcm_url.hpp"

#include <arpa/inet.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace tars::client
{

namespace
{

long read_rmem_max()
{
    std::ifstream f("/proc/sys/net/core/rmem_max");
    long v = -1;
    f >> v;
    return f ? v : -1;
}

bool parse_number(const std::string &s, long *out)
{
    char *end;
    long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end)
        return false;
    *out = v;
    return true;
}

} // namespace

bool check_lcm_url(const std::string &url_in, long message_bytes, std::string *warning,
                   std::string *err)
{
    warning->clear();
    std::string url = url_in;
    if (url.empty()) { // what LCM will use: $LCM_DEFAULT_URL or its built-in default
        const char *env = std::getenv("LCM_DEFAULT_URL");
        url = env && *env ? env : "udpm://239.255.76.67:7667?ttl=0";
    }
    auto sep = url.find("://");
    if (sep == std::string::npos) {
        *err = "'" + url + "': not a URL (expected e.g. udpm://239.255.76.67:7667?ttl=0)";
        return false;
    }
    std::string scheme = url.substr(0, sep);
    if (scheme == "memq" || scheme == "file" || scheme == "tcpq")
        return true;
    if (scheme != "udpm") {
        *err = "'" + url + "': unknown scheme '" + scheme + "' (udpm, memq, file, tcpq)";
        return false;
    }
    std::string rest = url.substr(sep + 3), query;
    auto q = rest.find('?');
    if (q != std::string::npos) {
        query = rest.substr(q + 1);
        rest = rest.substr(0, q);
    }
    std::string addr = rest, port = "7667";
    auto colon = rest.find(':');
    if (colon != std::string::npos) {
        addr = rest.substr(0, colon);
        port = rest.substr(colon + 1);
    }
    in_addr a{};
    if (!addr.empty() &&
        (inet_pton(AF_INET, addr.c_str(), &a) != 1 || (ntohl(a.s_addr) >> 28) != 0xE)) {
        *err = "'" + url + "': '" + addr + "' is not an IPv4 multicast address (224.0.0.0/4)";
        return false;
    }
    long portnum;
    if (!parse_number(port, &portnum) || portnum < 1 || portnum > 65535) {
        *err = "'" + url + "': port '" + port + "' is not 1..65535";
        return false;
    }
    long recv_buf = -1;
    std::stringstream ss(query);
    std::string kv;
    while (std::getline(ss, kv, '&')) {
        auto eq = kv.find('=');
        std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
        long n;
        if (k == "ttl" || k == "recv_buf_size") {
            if (!parse_number(v, &n) || n < 0) {
                *err = "'" + url + "': " + k + "='" + v + "' is not a non-negative number";
                return false;
            }
            if (k == "recv_buf_size")
                recv_buf = n;
        }
    }
    // A pair travels as ~64 KB fragments that arrive back to back; the
    // receive buffer must hold at least two pairs while we render one.
    long need = 2 * message_bytes;
    long rmem = read_rmem_max();
    char buf[400];
    if (recv_buf < 0) {
        std::snprintf(buf, sizeof buf,
                      "no recv_buf_size in the LCM URL: the default socket buffer (~200 KB) "
                      "loses most fragments of a %ld KB stereo pair; add "
                      "recv_buf_size=%ld",
                      message_bytes / 1024, need);
        *warning = buf;
    } else if (rmem >= 0 && recv_buf > rmem) {
        std::snprintf(buf, sizeof buf,
                      "recv_buf_size=%ld but net.core.rmem_max is %ld, so the kernel gives "
                      "only %ld; raise it (as root: sysctl -w net.core.rmem_max=%ld)",
                      recv_buf, rmem, rmem, recv_buf);
        *warning = buf;
    }
    return true;
}

} // namespace tars::client
