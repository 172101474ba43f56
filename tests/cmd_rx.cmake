# TARS_COMMAND's own socket in tars-server (server/app/cmd_rx.h): the LC02
# parse, and over real multicast that every datagram is handed over, counted
# as malformed, or counted as dropped by the kernel.
tars_check_test(test_cmd_rx SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_cmd_rx.c
                LIBS tars_server_app tars_lcm_attack)

# The inbound socket's own reassembly of fragmented LCM messages
# (server/app/lcm_frag.h): whole messages back, every lie about sizes refused.
tars_check_test(test_lcm_frag SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lcm_frag.c
                LIBS tars_server_app)
