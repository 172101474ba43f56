# tars_auth: shared keys, HMAC-SHA256 signing and raw-bytes verification of
# plan_t / command_t, replay protection (docs/safety.md). Signer (clients)
# and verifier (tars-server) are one library so they cannot drift apart.
add_library(tars_auth STATIC auth_key.c auth_sign.c auth_verify.c)
target_include_directories(tars_auth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_auth PUBLIC tars_proto tars_base PkgConfig::SODIUM)
