# tars_plan: plans in memory, the executor's interpolation, whole-plan
# validation against the server's own PUMA 560 model, plan hash
# (docs/safety.md). Used by the server and, unchanged, by tars-plan validate.
add_library(tars_plan STATIC robot_model.c plan.c plan_validate.c)
target_include_directories(tars_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan PUBLIC tars_proto PkgConfig::SODIUM m)
