# tars-server's control glue (server/app/exec_control.c) against a robot
# link on a real pty whose other end the test holds: the STOP retry when the
# tty refuses it (-EAGAIN), and no motion overtakes it (a signed plan over real
# multicast, in run_all.sh's namespace).
tars_check_test(test_exec_control SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_exec_control.c
                LIBS tars_server_app)
