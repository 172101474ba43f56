// The client's hook into the live registration error
// (client/calib/registration_error.hpp): where the measurement goes in the
// HUD and in pairs.csv. Kept apart from main.cpp's frame loop on purpose.
#pragma once

#include "calib/registration_error.hpp"
#include "render/hud.hpp"

#include <cmath>
#include <string>

namespace tars::client
{

// flange_marker.yaml beside the left pose file (tars-calib register writes
// it there with the poses), else the lab's default mount.
inline bool load_registration_marker(const std::string &left_pose, calib::FlangeMarker *m,
                                     std::string *err)
{
    size_t s = left_pose.find_last_of('/');
    return calib::load_flange_marker(s == std::string::npos ? "." : left_pose.substr(0, s), m, err);
}

inline void registration_to_hud(const calib::RegistrationError &r, render::HudState *h)
{
    for (int e = 0; e < 2; ++e) {
        h->reg_measured[size_t(e)] = r.eye[e].seen;
        h->reg_px[size_t(e)] = r.eye[e].mean_px;
    }
    h->reg_untrusted = r.untrusted;
}

// pairs.csv's reg_left_px, reg_right_px: NaN (empty) where not measured.
inline void registration_columns(const calib::RegistrationError &r, double px[2])
{
    for (int e = 0; e < 2; ++e)
        px[e] = r.eye[e].seen ? r.eye[e].mean_px : std::nan("");
}

} // namespace tars::client
