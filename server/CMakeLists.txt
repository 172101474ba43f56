# tars-server (C11): the hardware daemon.
add_subdirectory(capture)   # V4L2 cameras, pairing, double buffer
add_subdirectory(serial)    # the one tty layer: serial:PATH?baud=N, raw mode, I/O
add_subdirectory(robot)     # serial link to the robot controller
add_subdirectory(auth)      # tars-keygen (the signing code is proto/auth/)
add_subdirectory(master)    # the master arm over a USB DAQ (libusb) or serial
add_subdirectory(exec)      # plan execution: executor, commands, lease, heartbeat
add_subdirectory(app)       # tars-server main: config, threads, LCM
