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
  DEPENDS ${TARS_LCM_FILES}
  COMMENT "lcm-gen: proto/*.lcm -> C and C++")
add_custom_target(tars_proto_gen DEPENDS ${GEN_HPP})

# C types (server, shims, C tests)
add_library(tars_proto STATIC ${GEN_C})
target_include_directories(tars_proto PUBLIC ${GEN}/c)
target_link_libraries(tars_proto PUBLIC PkgConfig::LCM)

# C++ types are header-only
add_library(tars_proto_cpp INTERFACE)
add_dependencies(tars_proto_cpp tars_proto_gen)
target_include_directories(tars_proto_cpp INTERFACE ${GEN}/cpp)
target_link_libraries(tars_proto_cpp INTERFACE PkgConfig::LCM)

# The serial wire protocol between the server and robot controllers
add_subdirectory(wire)
# Command-line helpers every tool shares (joint lists)
add_subdirectory(cli)
# Host-setup diagnostics (multicast route, device groups)
add_subdirectory(host)
