# tars_host: host-setup diagnostics every tool shares (multicast route,
# device groups); plain C, used from C and C++.
add_library(tars_host STATIC lcm_route.c device_access.c)
target_include_directories(tars_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
