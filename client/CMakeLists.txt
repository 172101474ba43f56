# tars-client (C++17): kinematics, rendering, operator tools.
add_subdirectory(kin)       # robot models, FK/IK/Jacobian, tars-kin
add_subdirectory(render)    # GL context, camera model, meshes, compositing, tars-render
add_subdirectory(plan)      # plan files and plan sending, shared by tars-plan and the window
add_subdirectory(tools)     # tars-plan
add_subdirectory(calib)     # tars-calib: stereo calibration, registration, imports
add_subdirectory(app)       # tars-client main: LCM, headless output
