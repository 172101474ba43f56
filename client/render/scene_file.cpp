#include "render/scene_file.hpp"

#include "render/camera_model.hpp"
#include "render/yaml_matrix.hpp"

#include <set>
#include <vector>

namespace tars::render
{

namespace
{

bool vec3(const YAML::Node &n, const std::string &key, Eigen::Vector3d *out, std::string *err)
{
    std::vector<double> v;
    if (!yaml_vector(n, key, 3, &v, err))
        return false;
    *out = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
}

bool positive(double v, const std::string &field, std::string *err)
{
    if (v > 0.0)
        return true;
    *err = field + ": must be positive";
    return false;
}

// One object; *err is "FIELD: reason" relative to the object.
bool parse_object(const YAML::Node &o, SceneGeometry *g, std::set<int> *ids, std::string *err)
{
    if (!o.IsMap()) {
        *err = "not a map";
        return false;
    }
    std::string type;
    int id = 0;
    if (!yaml_string(o, "type", &type, err) || !yaml_int(o, "id", &id, err))
        return false;
    if (id < 8 || id > 255) {
        *err = "id: " + std::to_string(id) + " is outside 8..255 (0..7 are background and arm)";
        return false;
    }
    if (!ids->insert(id).second) {
        *err = "id: " + std::to_string(id) + " is used twice";
        return false;
    }
    const uint8_t uid = static_cast<uint8_t>(id);
    if (type == "sphere") {
        Sphere s{};
        s.id = uid;
        if (!yaml_double(o, "radius", &s.radius, err) || !positive(s.radius, "radius", err) ||
            !vec3(o, "position", &s.centre_base, err))
            return false;
        g->spheres.push_back(s);
        return true;
    }
    if (type == "box") {
        Box b{};
        b.id = uid;
        if (!vec3(o, "size", &b.size, err))
            return false;
        if (!(b.size.minCoeff() > 0.0)) {
            *err = "size: all three edges must be positive";
            return false;
        }
        b.T_base_box = Eigen::Isometry3d::Identity();
        if (o["T_base_object"].IsDefined()) {
            std::vector<double> m;
            if (!yaml_matrix(o, "T_base_object", 4, 4, &m, err))
                return false;
            std::string e;
            if (!rigid_from_rowmajor(m.data(), &b.T_base_box, &e)) {
                *err = "T_base_object: " + e;
                return false;
            }
        } else {
            Eigen::Vector3d p;
            if (!vec3(o, "position", &p, err)) {
                *err = "T_base_object/position: a box needs one of them (" + *err + ")";
                return false;
            }
            b.T_base_box.translation() = p;
        }
        g->boxes.push_back(b);
        return true;
    }
    if (type == "cylinder") {
        Cylinder c{};
        c.id = uid;
        if (!yaml_double(o, "radius", &c.radius, err) || !positive(c.radius, "radius", err) ||
            !vec3(o, "p0", &c.p0_base, err) || !vec3(o, "p1", &c.p1_base, err))
            return false;
        if ((c.p1_base - c.p0_base).norm() <= 0.0) {
            *err = "p1: equals p0 (zero-length cylinder)";
            return false;
        }
        g->cylinders.push_back(c);
        return true;
    }
    *err = "type: '" + type + "' is not sphere, box or cylinder";
    return false;
}

} // namespace

bool load_scene_file(const std::string &path, SceneGeometry *out, std::string *err)
{
    YAML::Node root;
    if (!yaml_load_file(path, &root, err))
        return false;
    YAML::Node objs = root["objects"];
    if (!objs.IsDefined()) {
        if (err)
            *err = path + ": objects: missing field";
        return false;
    }
    // `objects: []` or `objects:` (null) is a valid empty scene.
    if (!objs.IsNull() && !objs.IsSequence()) {
        if (err)
            *err = path + ": objects: expected a sequence";
        return false;
    }
    SceneGeometry g;
    std::set<int> ids;
    for (size_t i = 0; objs.IsSequence() && i < objs.size(); ++i) {
        std::string e;
        if (!parse_object(objs[i], &g, &ids, &e)) {
            if (err)
                *err = path + ": objects[" + std::to_string(i) + "]." + e;
            return false;
        }
    }
    *out = std::move(g);
    return true;
}

} // namespace tars::render
