# tars-client (C++17): kinematics, rendering, operator tools.
add_subdirectory(kin)       # robot models, FK/IK/Jacobian, tars-kin
add_subdirectory(render)    # GL context, camera model, meshes, compositing, tars-render
add_subdirectory(depth)     # stereo depth, occlusion, 3D pointer, voxel obstacles, tars-point
add_subdirectory(plan)      # plan files and plan sending, shared by tars-plan and the window
add_subdirectory(tools)     # tars-plan
add_subdirectory(calib)     # tars-calib: stereo calibration, registration, imports
add_subdirectory(operator)  # the operator's input state machine, plan authoring, scripts
add_subdirectory(app)       # frame pipeline, headless sink, tars-client main
add_subdirectory(ui)        # the operator's window: SDL2 + Dear ImGui
add_subdirectory(status)    # tars-status: live view of TARS_STATUS and channel rates
add_subdirectory(netem)     # tars-netem: impaired LCM relay
add_subdirectory(latency)   # tars-latency, stage stamps, clock offset
