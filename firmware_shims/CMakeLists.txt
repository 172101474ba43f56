# Emulated hardware: the same wire protocols the real devices speak.
add_subdirectory(v4l2emu)   # LD_PRELOAD V4L2 camera emulator
add_subdirectory(puma_emu)  # PUMA controller on a pseudo-terminal
add_subdirectory(master_emu) # master-arm DAQ board
add_subdirectory(lab_scene) # the emulated lab filmed: robot + scene rendered for the cameras
add_subdirectory(lab)       # tars-lab: emulators + server in one command
add_subdirectory(controller) # the controller side (Cortex-M reference firmware), also on a host pty
