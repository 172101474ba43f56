# TARS build. The top-level Makefile drives this (see docs/build.md).
cmake_minimum_required(VERSION 3.25)
project(tars C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TARS_ASAN "Build with AddressSanitizer and UBSan" OFF)

# Debug info: full (-g, the default) or lines (-g1: files, lines and
# function names, enough for backtraces, perf and sanitizer reports, not
# for local variables in gdb). The Eigen- and OpenCV-heavy files compile
# about a third faster with lines; CI builds with it (.ci/run).
set(TARS_DEBUG_INFO full CACHE STRING "Debug info of Debug/RelWithDebInfo builds: full or lines")
set_property(CACHE TARS_DEBUG_INFO PROPERTY STRINGS full lines)
if(TARS_DEBUG_INFO STREQUAL "lines")
  add_compile_options($<$<CONFIG:RelWithDebInfo,Debug>:-g1>)
elseif(NOT TARS_DEBUG_INFO STREQUAL "full")
  message(FATAL_ERROR "TARS_DEBUG_INFO=${TARS_DEBUG_INFO}: want full or lines")
endif()

# Our own code: warnings are errors. Generated LCM code gets the same flags.
set(TARS_WARNINGS -Wall -Wextra -Werror -Wshadow -Wformat=2 -Wno-unused-parameter)
add_compile_options(${TARS_WARNINGS})
# glibc: expose POSIX/GNU interfaces (clock_nanosleep, ppoll, memfd_create...)
add_compile_definitions(_GNU_SOURCE)
if(TARS_ASAN)
  # -fno-sanitize=vptr: GCC 12's vptr check breaks LCM's C++ member-function
  # subscriptions (lcm-cpp-impl.hpp cb_func is called with a bogus user
  # pointer; reproduced with a 5-line program). Everything else of UBSan stays.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# libFuzzer build (make fuzz, tests/fuzz.cmake): every library instrumented
# for coverage; the fuzz targets add -fsanitize=fuzzer at link time.
option(TARS_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(TARS_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
# LCM 1.5.3, the C SDK of the registry's wheel that `make deps` unpacks into
# build/third_party (docs/build.md: Debian's 1.3.1 lets two datagrams write
# past a heap buffer). Linked statically: Debian's vulnerable liblcm.so.1 has
# the same soname, so no run-time search path can pick it up by mistake.
set(TARS_LCM_ROOT ${CMAKE_SOURCE_DIR}/build/third_party/lcm-1.5.3 CACHE PATH
    "LCM 1.5.3 SDK unpacked from its wheel by make deps")
pkg_check_modules(GLIB REQUIRED IMPORTED_TARGET glib-2.0)
add_library(GLib2::glib ALIAS PkgConfig::GLIB) # what the wheel's lcm-static links
find_package(lcm 1.5.3 EXACT CONFIG REQUIRED PATHS ${TARS_LCM_ROOT}/lib/lcm/cmake NO_DEFAULT_PATH)
add_library(tars_lcm INTERFACE)
target_link_libraries(tars_lcm INTERFACE lcm-static)
# Every target links LCM through this name (kept from the pkg-config days).
add_library(PkgConfig::LCM ALIAS tars_lcm)
pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EIGEN REQUIRED IMPORTED_TARGET eigen3)
pkg_check_modules(YAMLCPP REQUIRED IMPORTED_TARGET yaml-cpp)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Threads REQUIRED)

# tars_check_test(NAME SOURCES... LIBS ...): a Check suite, built into
# build/tests/NAME and listed in build/tests/suites.txt for tests/run_all.sh.
set(TARS_TEST_DIR ${CMAKE_BINARY_DIR}/tests)
file(WRITE ${TARS_TEST_DIR}/suites.txt "")
function(tars_check_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} tars_base PkgConfig::CHECK Threads::Threads)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TARS_TEST_DIR})
  file(APPEND ${TARS_TEST_DIR}/suites.txt "${name}\n")
endfunction()

add_subdirectory(proto)
add_subdirectory(firmware_shims)
add_subdirectory(server)
add_subdirectory(client)
# make install / make deb; after client so every tool target exists.
add_subdirectory(server/dist)
add_subdirectory(tests)
