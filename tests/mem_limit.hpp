// For tests of loaders that must refuse a huge input before building it:
// caps the (forked) test process's address space at what it maps now plus
// `extra` bytes, so a loader that builds the whole document dies of
// std::bad_alloc and the test fails, instead of only taking long (tests never
// assert a time). Not under AddressSanitizer, which maps terabytes of shadow.
#pragma once

#include <sys/resource.h>

#include <cstdio>

#if defined(__SANITIZE_ADDRESS__)
#define TARS_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TARS_TEST_ASAN 1
#endif
#endif

inline void limit_address_space(unsigned long extra)
{
#ifndef TARS_TEST_ASAN
    unsigned long kb = 0;
    if (std::FILE *f = std::fopen("/proc/self/status", "r")) {
        char line[256];
        while (std::fgets(line, sizeof line, f))
            if (std::sscanf(line, "VmSize: %lu kB", &kb) == 1)
                break;
        std::fclose(f);
    }
    rlimit r{kb * 1024 + extra, kb * 1024 + extra};
    setrlimit(RLIMIT_AS, &r);
#else
    (void)extra;
#endif
}
