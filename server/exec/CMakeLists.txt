# tars_exec: the plan executor as a pure state machine (no threads, devices
# or LCM; time is injected): commands, control lease, operator heartbeat,
# protective stops (docs/safety.md, "Execution"); and the streaming executor
# of direct teleoperation (stream.c, "Direct teleoperation"). tars-server drives both.
add_library(tars_exec STATIC exec.c stream.c)
target_include_directories(tars_exec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_exec PUBLIC tars_plan tars_base tars_wire tars_proto m)
