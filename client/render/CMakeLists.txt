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
  PUBLIC PkgConfig::EIGEN PkgConfig::YAMLCPP opencv_core opencv_imgproc
  PRIVATE PkgConfig::OSMESA opencv_calib3d)
target_include_directories(tars_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The command-line renderer needs joint angles -> geometry, hence tars_kin.
add_executable(tars-render tars_render_main.cpp)
target_link_libraries(tars-render PRIVATE tars_render tars_kin opencv_imgcodecs)
