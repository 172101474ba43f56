# LCM types: C and C++ generated into the build tree by lcm-gen, never committed.
file(GLOB TARS_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(GEN ${CMAKE_BINARY_DIR}/gen)
set(GEN_C "")
set(GEN_HPP "")
foreach(f ${TARS_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND GEN_C ${GEN}/c/tars_${n}.c)
  list(APPEND GEN_HPP ${GEN}/cpp/tars/${n}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${GEN_C} ${GEN_HPP}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN}/c ${GEN}/cpp
  COMMAND lcm-gen -c --c-cpath ${GEN}/c --c-hpath ${GEN}/c
          -x --cpp-std c++11 --cpp-hpath ${GEN}/cpp ${TARS_LCM_FILES}
  DEPENDS ${TARS_LCM_FILES} lcm-gen
  COMMENT "lcm-gen ${lcm_VERSION}: proto/*.lcm -> C and C++")
add_custom_target(tars_proto_gen DEPENDS ${GEN_HPP})

# C types (server, shims, C tests)
add_library(tars_proto STATIC ${GEN_C} lcm_version_check.c)
target_include_directories(tars_proto PUBLIC ${GEN}/c)
target_link_libraries(tars_proto PUBLIC PkgConfig::LCM tars_base)

# C++ types are header-only
add_library(tars_proto_cpp INTERFACE)
add_dependencies(tars_proto_cpp tars_proto_gen)
# the generated types, and proto/cpp/untrusted_decode.hpp (decoding them from
# untrusted bytes)
target_include_directories(tars_proto_cpp INTERFACE ${GEN}/cpp ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(tars_proto_cpp INTERFACE PkgConfig::LCM tars_base)

# The shared protocol core: what the server and its clients must compute
# identically (docs/architecture.md, "Floors").
add_subdirectory(base)  # one clock, the robot's measured state
add_subdirectory(wire)  # the serial wire protocol between server and controllers
add_subdirectory(plan)  # plan model, interpolation, validation, hash, status names
add_subdirectory(auth)  # keys, signing, verification, replay protection
add_subdirectory(cli)   # command-line helpers every tool shares (joint lists)
add_subdirectory(host)  # host-setup diagnostics (multicast route, device groups)
