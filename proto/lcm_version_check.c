/* Refuses to build against an LCM older than 1.5.3. Debian 12's 1.3.1 has
 * no lcm_version.h and checks a fragment's offset in 32-bit arithmetic that
 * wraps, so two datagrams write attacker bytes outside the reassembly
 * buffer (docs/build.md). The build takes LCM from build/third_party. */
#include <lcm/lcm_version.h>

#if LCM_VERSION_MAJOR * 10000 + LCM_VERSION_MINOR * 100 + LCM_VERSION_PATCH < 10503
#error "LCM >= 1.5.3 required (docs/build.md); the include path found an older one"
#endif

/* The version the binaries were built with, for logs and tests. */
const char tars_lcm_version[] = LCM_VERSION_STRING;
