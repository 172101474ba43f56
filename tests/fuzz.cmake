# libFuzzer targets (clang only, -DTARS_FUZZ=ON; `make fuzz` builds them in
# build/fuzz and runs each, tests/fuzz/run_fuzz.sh). The whole tree is then
# compiled with -fsanitize=fuzzer-no-link (top-level CMakeLists.txt), so the
# libraries a target links carry coverage too. Seed corpora are in
# tests/fuzz/corpus/<target>/. Every target is listed in
# build/fuzz/tests/fuzzers.txt.
if(TARS_FUZZ)
  file(WRITE ${TARS_TEST_DIR}/fuzzers.txt "fuzz_wire\n")
  function(tars_fuzz name)
    cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${F_SOURCES})
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TARS_TEST_DIR})
    file(APPEND ${TARS_TEST_DIR}/fuzzers.txt "${name}\n")
  endfunction()

  tars_fuzz(fuzz_auth SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_auth.c LIBS tars_auth tars_proto)
  # The two client files themselves, not tars_client_app (which drags the
  # renderer and GL into a fuzz build).
  tars_fuzz(fuzz_client_frame
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_client_frame.cpp
            ${PROJECT_SOURCE_DIR}/client/app/frame_rx.cpp
            ${PROJECT_SOURCE_DIR}/client/app/frame_decode.cpp
    LIBS tars_proto_cpp PkgConfig::TURBOJPEG PkgConfig::EIGEN opencv_core opencv_imgproc)
  target_include_directories(fuzz_client_frame PRIVATE ${PROJECT_SOURCE_DIR}/client/app
                             ${PROJECT_SOURCE_DIR}/client)

  # The master arm's packets (USB and serial framing), identity reply and
  # calibration file, through the link/dead-man state machine.
  tars_fuzz(fuzz_master SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_master.c LIBS tars_master)
  target_include_directories(fuzz_master PRIVATE ${CMAKE_CURRENT_LIST_DIR}/fuzz)

  # The loaders' own source files, not tars_render (OSMesa and GL) or
  # tars_server_app (every device): only what reads the file is linked.
  set(yaml_files ${PROJECT_SOURCE_DIR}/client/render/yaml_matrix.cpp
                 ${PROJECT_SOURCE_DIR}/client/render/camera_model.cpp)
  tars_fuzz(fuzz_camera SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_camera.cpp ${yaml_files}
            LIBS tars_base PkgConfig::EIGEN PkgConfig::YAMLCPP)
  tars_fuzz(fuzz_scene SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_scene.cpp ${yaml_files}
            ${PROJECT_SOURCE_DIR}/client/render/scene_file.cpp
            LIBS tars_base PkgConfig::EIGEN PkgConfig::YAMLCPP)
  foreach(t fuzz_camera fuzz_scene)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/client ${CMAKE_CURRENT_LIST_DIR}/fuzz)
  endforeach()

  # Robot descriptions: the DH-table YAML and the URDF, one source.
  tars_fuzz(fuzz_robot SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_robot.cpp LIBS tars_kin)
  tars_fuzz(fuzz_urdf SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_robot.cpp LIBS tars_kin)
  target_compile_definitions(fuzz_urdf PRIVATE FUZZ_URDF=1)

  tars_fuzz(fuzz_plan SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_plan.cpp LIBS tars_plan_file)
  target_include_directories(fuzz_plan PRIVATE ${CMAKE_CURRENT_LIST_DIR}/fuzz)

  # The server's inbound socket: LC03 reassembly and the clock ping's
  # checks, before anything is verified.
  tars_fuzz(fuzz_inbound SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_inbound.c
            ${PROJECT_SOURCE_DIR}/server/app/lcm_frag.c ${PROJECT_SOURCE_DIR}/server/app/clock_pong.c
            LIBS tars_proto)
  target_include_directories(fuzz_inbound PRIVATE ${PROJECT_SOURCE_DIR}/server/app)

  tars_fuzz(fuzz_server_config SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz/fuzz_server_config.c
            ${PROJECT_SOURCE_DIR}/server/app/config.c LIBS tars_base)
  target_include_directories(fuzz_server_config PRIVATE ${PROJECT_SOURCE_DIR}/server/app
                             ${CMAKE_CURRENT_LIST_DIR}/fuzz)
endif()
