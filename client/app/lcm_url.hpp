// Checks an LCM URL before handing it to LCM, which only says "failed":
// names the part at fault, and warns when a UDP multicast receiver's socket
// buffer cannot hold a stereo pair (the kernel then drops fragments).
#pragma once

#include <string>

namespace tars::client
{

// false + *err for a URL LCM cannot use (unknown scheme, bad address/port,
// non-numeric option). *warning is set (possibly empty) on success.
bool check_lcm_url(const std::string &url, long message_bytes, std::string *warning,
                   std::string *err);

} // namespace tars::client
