# tars-plan: validate, send, stop, here (docs/safety.md). No tty code: it
# links only the shared core (proto/) and the client's plan room.
add_executable(tars-plan tars_plan_main.cpp)
target_link_libraries(tars-plan PRIVATE tars_plan_net tars_plan_file tars_cli tars_host)

# tars-teleop: direct teleoperation, master arm -> signed TARS_TELEOP stream
# (docs/safety.md, "Direct teleoperation").
add_executable(tars-teleop tars_teleop_main.cpp)
target_link_libraries(tars-teleop PRIVATE tars_plan_net)
