# tars-puma-emu: PUMA 560 controller emulator on a pseudo-terminal, with
# line-fault injection, an e-stop input and a control socket for tests.
add_executable(tars-puma-emu puma_emu.c emu_ctrl.c emu_args.c servo.c pty.c line_faults.c
  bench_socket.c)
# tars_truth_ring (firmware_shims/lab_scene): --truth for the filmed lab.
target_link_libraries(tars-puma-emu PRIVATE tars_wire tars_truth_ring tars_base tars_cli m)
