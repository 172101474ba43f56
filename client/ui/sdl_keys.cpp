#include "sdl_keys.hpp"

namespace tars::ui
{

using tars::op::Key;

Key key_from_sdl(SDL_Keycode k)
{
    switch (k) {
    case SDLK_F1:
        return Key::kF1;
    case SDLK_F2:
        return Key::kF2;
    case SDLK_F3:
        return Key::kF3;
    case SDLK_F4:
        return Key::kF4;
    case SDLK_F5:
        return Key::kF5;
    case SDLK_F6:
        return Key::kF6;
    case SDLK_F7:
        return Key::kF7;
    case SDLK_F11:
        return Key::kF11;
    case SDLK_PAGEUP:
        return Key::kPageUp;
    case SDLK_PAGEDOWN:
        return Key::kPageDown;
    case SDLK_LEFT:
        return Key::kLeft;
    case SDLK_RIGHT:
        return Key::kRight;
    case SDLK_HOME:
        return Key::kHome;
    case SDLK_END:
        return Key::kEnd;
    case SDLK_UP:
        return Key::kUp;
    case SDLK_DOWN:
        return Key::kDown;
    case SDLK_x:
        return Key::kX;
    case SDLK_y:
        return Key::kY;
    case SDLK_z:
        return Key::kZ;
    case SDLK_INSERT:
        return Key::kInsert;
    case SDLK_DELETE:
        return Key::kDelete;
    case SDLK_ESCAPE:
        return Key::kEscape;
    case SDLK_RETURN:
    case SDLK_KP_ENTER:
        return Key::kReturn;
    case SDLK_SPACE:
        return Key::kSpace;
    case SDLK_b:
        return Key::kB;
    case SDLK_l:
        return Key::kL;
    case SDLK_n:
        return Key::kN;
    case SDLK_o:
        return Key::kO;
    case SDLK_p:
        return Key::kP;
    case SDLK_r:
        return Key::kR;
    case SDLK_s:
        return Key::kS;
    case SDLK_v:
        return Key::kV;
    default:
        return Key::kNone;
    }
}

bool event_from_sdl(const SDL_Event &e, int64_t now_us, tars::op::Event *out)
{
    if (e.type != SDL_KEYDOWN && e.type != SDL_KEYUP)
        return false;
    const Key k = key_from_sdl(e.key.keysym.sym);
    if (k == Key::kNone)
        return false;
    tars::op::Mods m;
    m.shift = e.key.keysym.mod & KMOD_SHIFT;
    m.ctrl = e.key.keysym.mod & KMOD_CTRL;
    *out = e.type == SDL_KEYDOWN ? tars::op::Event::key_down(k, m, now_us)
                                 : tars::op::Event::key_up(k, now_us);
    out->repeat = e.key.repeat != 0;
    return true;
}

} // namespace tars::ui
