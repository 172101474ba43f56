// SDL keyboard events -> the operator's keys (operator/keys.hpp).
#pragma once

#include <SDL.h>

#include "operator/input_event.hpp"

namespace tars::ui
{

// kNone for keys the operator map does not use.
tars::op::Key key_from_sdl(SDL_Keycode k);
// A key-down/up event for the state machine, or false when the key is not
// in the map.
bool event_from_sdl(const SDL_Event &e, int64_t now_us, tars::op::Event *out);

} // namespace tars::ui
