# The operator's window: SDL2 (libsdl2-dev) and Dear ImGui 1.86
# (libimgui-dev), whose SDL and SDL_Renderer backends Debian ships only as
# example sources: compiled here, without our warning flags (third-party).
pkg_check_modules(SDL2 REQUIRED IMPORTED_TARGET sdl2)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
set(IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
add_library(tars_imgui_backends STATIC ${IMGUI_BACKENDS}/imgui_impl_sdl.cpp
            ${IMGUI_BACKENDS}/imgui_impl_sdlrenderer.cpp)
target_compile_options(tars_imgui_backends PRIVATE -w)
target_include_directories(tars_imgui_backends PUBLIC /usr/include/imgui/backends)
target_link_libraries(tars_imgui_backends PUBLIC PkgConfig::IMGUI PkgConfig::SDL2)

add_library(tars_ui STATIC sdl_keys.cpp view_mode.cpp texture_sink.cpp sdl_window.cpp
            hud_bar.cpp plan_panel.cpp send_panel.cpp depth_panel.cpp frame_cache.cpp panel_layout.cpp
            window_loop.cpp)
target_include_directories(tars_ui PUBLIC ${CMAKE_SOURCE_DIR}/client ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_ui PUBLIC tars_client_app tars_imgui_backends)
