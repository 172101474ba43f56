# tars_base: header-only basics every floor above proto/ shares: the one
# clock helper (tars_time.h) and the robot's measured state (robot_state.h).
add_library(tars_base INTERFACE)
target_include_directories(tars_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
