# teleop_task: one run of the delay experiment (direct teleoperation against
# plan-then-execute through tars-netem) and its plot; not a `make bench`
# metric (a full sweep takes minutes): tests/bench/teleop_experiment.sh,
# `make teleop-experiment`, docs/latency.md.
add_executable(teleop_task ${CMAKE_CURRENT_LIST_DIR}/teleop_task.cpp)
target_link_libraries(teleop_task PRIVATE tars_plan_net tars_plan tars_proto tars_base
                      opencv_core opencv_imgproc opencv_imgcodecs)
set_target_properties(teleop_task PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TARS_BENCH_DIR})
add_dependencies(teleop_task tars-server tars-teleop tars-netem tars-puma-emu)
