// The static part of the filmed lab: floor, walls, vignetting. Computed once
// per camera by ray casting every output pixel (through the calibration's
// lens distortion, so straight floor seams bend exactly as the overlay's
// lines do), never per frame.
#pragma once

#include "render/camera_model.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace tars::lab {

struct Background {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;     // packed RGB24, vignetting applied
    std::vector<uint16_t> gain;   // per pixel vignetting gain, 0..256 (256 = 1.0)
};

// Ray casts the lab as `cam` sees it, 2x2 supersampled. False + *err when the
// calibration cannot be inverted (a lens map that does not round-trip).
bool make_background(const render::CameraModel &cam, Background *out, std::string *err);

} // namespace tars::lab
