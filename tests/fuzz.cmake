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
endif()
