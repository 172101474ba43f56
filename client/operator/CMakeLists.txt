# The operator's input handling and plan authoring, without a window or LCM:
# the state machine the window, the headless loop and the tests all drive.
add_library(tars_operator STATIC keys.cpp phantom_jog.cpp plan_doc.cpp plan_check.cpp
            operator_state.cpp script.cpp)
target_include_directories(tars_operator PUBLIC ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_operator PUBLIC tars_kin tars_plan_file)
