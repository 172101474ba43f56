# tars-netem: the impaired LCM relay (docs/latency.md).
add_library(tars_netem STATIC impairment.cpp relay.cpp)
target_include_directories(tars_netem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_netem PUBLIC tars_base PkgConfig::LCM Threads::Threads)

add_executable(tars-netem tars_netem_main.cpp)
target_link_libraries(tars-netem PRIVATE tars_netem)
