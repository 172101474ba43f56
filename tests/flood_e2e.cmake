# A flood on the command channels while a plan runs (issue 14), with real
# processes over real multicast: tars-puma-emu, tars-server --key, tars-plan
# send, and garbage from tests/lcm_attack.c. No rates are asserted here
# (bench_flood measures them): the plan completes and a STOP wins under a
# flood well below the machine's limit, and a flood beyond what the
# command socket holds aborts the plan, saying why (COMMANDS_LOST).
tars_check_test(test_flood SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_flood.c
                LIBS tars_lcm_attack tars_auth tars_proto tars_test_proc m)
target_compile_definitions(test_flood PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_flood tars-server tars-plan tars-puma-emu)
