# Rendering: GL context (OSMesa), camera model + distortion, meshes,
# overlay/mask rendering, compositing, scene files; and tars-render.
# Deliberately independent of kinematics: it draws a tars::SceneGeometry.
add_library(tars_render STATIC
  yaml_matrix.cpp
  camera_model.cpp
  distortion_map.cpp
  gl_context_osmesa.cpp
  mesh.cpp
  renderer.cpp
  composite.cpp
  scene_file.cpp
  layout.cpp hud.cpp
)
target_include_directories(tars_render PUBLIC ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_render
  PUBLIC tars_base PkgConfig::EIGEN PkgConfig::YAMLCPP opencv_core opencv_imgproc
  PRIVATE PkgConfig::OSMESA opencv_calib3d)
target_include_directories(tars_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The command-line renderer needs joint angles -> geometry, hence tars_kin.
add_executable(tars-render tars_render_main.cpp)
target_link_libraries(tars-render PRIVATE tars_render tars_kin tars_cli opencv_imgcodecs)

# GL backend factory + the EGL backend (surfaceless platform + FBO). EGL is
# optional at build time: without libEGL, make_egl_context() fails with a
# message and "auto" falls back to OSMesa.
target_sources(tars_render PRIVATE gl_context.cpp gl_context_egl.cpp)
pkg_check_modules(TARS_RENDER_EGL IMPORTED_TARGET egl)
if(TARS_RENDER_EGL_FOUND)
  target_link_libraries(tars_render PRIVATE PkgConfig::TARS_RENDER_EGL)
  target_compile_definitions(tars_render PRIVATE TARS_HAVE_EGL=1)
else()
  message(STATUS "tars_render: EGL not found, building the OSMesa backend only")
endif()
