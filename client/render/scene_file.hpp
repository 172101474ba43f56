// Scene objects (obstacles, targets) from a YAML file, in the robot base
// frame, metres. Used by tars-render --scene and by the client.
//
//   objects:
//     - {type: sphere, id: 20, radius: 0.05, position: [0.6, 0.2, 0.1]}
//     - {type: box, id: 21, size: [0.2, 0.1, 0.3],
//        T_base_object: {rows: 4, cols: 4, data: [16 numbers, row-major]}}
//     - {type: box, id: 22, size: [0.1, 0.1, 0.1], position: [0, 0.5, 0]}
//     - {type: cylinder, id: 23, radius: 0.03, p0: [0, 0, 0], p1: [0, 0, 0.4]}
//
// A box takes either T_base_object (pose) or position (axis-aligned). Ids
// must be 8..255 (0 is background, 1..7 are the arm's links and gripper) and
// unique within the file.
#pragma once

#include "scene/primitives.hpp"

#include <string>

namespace tars::render
{

// False + "PATH: objects[i].FIELD: reason" on any problem; *out untouched.
bool load_scene_file(const std::string &path, SceneGeometry *out, std::string *err);

} // namespace tars::render
