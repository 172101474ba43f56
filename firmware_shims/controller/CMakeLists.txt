# The controller's side of the serial protocol (docs/controller.md): the
# portable library of the Cortex-M reference firmware (cortex_m/, built by
# `make firmware` with arm-none-eabi-gcc), and tars-ctrl-host, the same
# sources on a pty for the tests.
add_library(tars_ctrl STATIC ctrl.c)
target_include_directories(tars_ctrl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_ctrl PUBLIC tars_wire)

add_executable(tars-ctrl-host ctrl_host.c)
target_link_libraries(tars-ctrl-host PRIVATE tars_ctrl tars_cli)
