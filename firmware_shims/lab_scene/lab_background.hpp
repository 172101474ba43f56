// The static part of the filmed lab: floor, walls, vignetting. Computed once
// per camera by ray casting every output pixel (through the calibration's
// lens distortion, so straight floor seams bend exactly as the overlay's
// lines do), never per frame.
#pragma once

#include "render/camera_model.hpp"
#include "scene/primitives.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace tars::lab
{

struct Background {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;   // packed RGB24, vignetting applied
    std::vector<uint16_t> gain; // per pixel vignetting gain, 0..256 (256 = 1.0)
    // At each pixel centre: the camera z (m) of the room or object seen
    // there (+inf: the open ceiling), and whether it is an object (the arm
    // is drawn over the room, but only where it is nearer than an object).
    std::vector<float> depth;
    std::vector<uint8_t> object;
};

// Ray casts the lab as `cam` sees it, 2x2 supersampled, with the static
// objects (painted, textured and shaded, so stereo can match on them; base
// frame). False + *err when the calibration cannot be inverted (a lens map
// that does not round-trip).
bool make_background(const render::CameraModel &cam, const SceneGeometry &objects, Background *out,
                     std::string *err);

} // namespace tars::lab
