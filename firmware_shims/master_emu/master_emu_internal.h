/* Shared parts of the emulator transports (emu_usb.c, emu_serial.c). */
#ifndef TARS_MASTER_EMU_INTERNAL_H
#define TARS_MASTER_EMU_INTERNAL_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "master_emu.h"

struct master_emu {
    pthread_mutex_t mu;   /* guards the transport's own state */
    emu_board_t *board;
    char path[128];
    void *impl;
    void (*destroy_impl)(master_emu_t *e);
};

master_emu_t *master_emu_alloc(const emu_board_config_t *bc, char *err, size_t errlen);

#endif
