# The emulated lab, filmed (docs/lab_scene.md).
#
# tars_truth_ring: the controller's ground-truth joint samples in shared
# memory; plain C, for the PUMA emulator (writer) and the scene (reader).
add_library(tars_truth_ring STATIC truth_ring.c)
target_include_directories(tars_truth_ring PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# libtars_lab_scene.so: a C-ABI plugin that the V4L2 emulator dlopens for
# source=scene, so the emulator itself stays plain C. Only the tars_lab_scene_*
# functions are exported; the static C++ libraries inside stay private so
# they never clash with a host process's own copies (tars-client has them).
add_library(tars_lab_scene SHARED lab_scene.cpp lab_background.cpp)
set_target_properties(tars_lab_scene PROPERTIES
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(tars_lab_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_lab_scene PRIVATE tars_truth_ring tars_depth tars_render tars_kin tars_base tars_calib_target
  opencv_calib3d)
target_link_options(tars_lab_scene PRIVATE LINKER:--exclude-libs,ALL LINKER:--no-undefined)
