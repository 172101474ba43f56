# tars_plan: plans in memory, the executor's interpolation, whole-plan
# validation against the server's own PUMA 560 model, plan hash, and the
# executor's reason/state names (docs/safety.md). One implementation of the
# contract, used unchanged by tars-server and by every client that checks a
# plan before sending it (tars-plan validate, the operator window).
add_library(tars_plan STATIC robot_model.c plan.c plan_validate.c exec_codes.c)
target_include_directories(tars_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan PUBLIC tars_proto tars_base PkgConfig::SODIUM m)
