# bench_exec: command->motion and STOP latencies measured on the controller's
# side of the serial line (tars-puma-emu's own --log), setpoints after any
# STOP over the whole run, and the TARS_JOINT_STATE rate, against a real
# tars-server --key.
tars_bench(bench_exec SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_exec.cpp
           LIBS tars_auth tars_plan tars_wire tars_proto tars_test_proc)
target_compile_definitions(bench_exec PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(bench_exec tars-server tars-puma-emu)
