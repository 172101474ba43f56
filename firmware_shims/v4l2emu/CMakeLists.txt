# libtars_v4l2emu.so: V4L2 cameras emulated in user space, loaded with
# LD_PRELOAD (docs/v4l2emu.md). Output: build/lib/libtars_v4l2emu.so.
add_library(tars_v4l2emu SHARED
  interpose.c
  ioctl.c
  queue.c
  producer.c
  pixfmt.c
  pattern.c
  image_source.c
  scene_source.c
  font5x7.c
  emu_config.c)
# Only the interposed libc functions and tars_v4l2emu_version are exported,
# so the emulator's internals never clash with the host's symbols.
set_target_properties(tars_v4l2emu PROPERTIES C_VISIBILITY_PRESET hidden)
target_link_libraries(tars_v4l2emu PRIVATE PkgConfig::TURBOJPEG Threads::Threads ${CMAKE_DL_LIBS})
# source=scene dlopens libtars_lab_scene.so (C ABI, lab_scene.h) from beside
# this library: only its header is used here, and building the emulator
# builds the plugin.
target_include_directories(tars_v4l2emu PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
add_dependencies(tars_v4l2emu tars_lab_scene)

# pattern_code.h (header-only encoder/decoder of the frame code) and the
# spec parser, for code and tests that read emulator frames or configs.
add_library(tars_v4l2emu_pattern INTERFACE)
target_include_directories(tars_v4l2emu_pattern INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
add_library(tars_v4l2emu_config STATIC emu_config.c)
target_include_directories(tars_v4l2emu_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
