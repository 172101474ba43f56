# tars-puma-emu: PUMA 560 controller emulator on a pseudo-terminal.
add_executable(tars-puma-emu puma_emu.c servo.c pty.c)
target_link_libraries(tars-puma-emu PRIVATE tars_wire m)
