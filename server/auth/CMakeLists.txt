# tars-keygen: makes a shared key file (the signing code is proto/auth/).
add_executable(tars-keygen tars_keygen.c)
target_link_libraries(tars-keygen PRIVATE tars_auth)
