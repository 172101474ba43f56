# tars-status: live view of a site's TARS_STATUS and channel rates.
add_library(tars_status_view STATIC status_view.cpp)
target_include_directories(tars_status_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_status_view PUBLIC tars_proto_cpp)

add_executable(tars-status tars_status_main.cpp)
target_link_libraries(tars-status PRIVATE tars_status_view tars_host)
