# Every binary in build/bin against docs/conventions.md's command-line habits.
tars_check_test(test_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.c)
target_compile_definitions(test_cli PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
# Runs whatever is built; depending on the tools makes "ninja test_cli" build them.
foreach(t tars-server tars-client tars-lab tars-kin tars-render tars-plan tars-keygen
          tars-puma-emu tars-master-emu tars-capture-probe tars-status tars-ctrl-host
          tars-teleop)
  if(TARGET ${t})
    add_dependencies(test_cli ${t})
  endif()
endforeach()
