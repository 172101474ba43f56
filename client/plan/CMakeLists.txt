# The client's room for plans, shared by tars-plan and the operator window:
# tars_plan_file: plan files (YAML) -> the shared C plan_t (proto/plan/), so
#   every client validates with exactly the server's code;
# tars_plan_net: signing, sending, heartbeat, following TARS_PLAN_STATUS,
#   STOP and the current pose, over LCM (proto/auth/ for the signatures);
#   PlanLink (plan_link.hpp) is the signing/publishing part the window uses too.
add_library(tars_plan_file STATIC plan_file.cpp)
target_include_directories(tars_plan_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_plan_file PUBLIC tars_plan PkgConfig::YAMLCPP)

add_library(tars_plan_net STATIC plan_net.cpp plan_link.cpp)
target_include_directories(tars_plan_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_net PUBLIC tars_plan_file tars_auth tars_plan tars_proto tars_host)
