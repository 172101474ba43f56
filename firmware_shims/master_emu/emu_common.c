/* Lifetime and accessors shared by both emulator transports. */
#include <stdio.h>
#include <stdlib.h>

#include "master_emu_internal.h"

master_emu_t *master_emu_alloc(const emu_board_config_t *bc, char *err, size_t errlen)
{
    master_emu_t *e = calloc(1, sizeof(*e));
    if (!e) {
        snprintf(err, errlen, "master-emu: out of memory");
        return NULL;
    }
    pthread_mutex_init(&e->mu, NULL);
    e->board = emu_board_create(bc);
    if (!e->board) {
        snprintf(err, errlen, "master-emu: rate_hz %u: must be 1..8000", bc->rate_hz);
        pthread_mutex_destroy(&e->mu);
        free(e);
        return NULL;
    }
    return e;
}

void master_emu_destroy(master_emu_t *e)
{
    if (!e)
        return;
    if (e->destroy_impl)
        e->destroy_impl(e);
    emu_board_destroy(e->board);
    pthread_mutex_destroy(&e->mu);
    free(e);
}

emu_board_t *master_emu_board(master_emu_t *e)
{
    return e->board;
}

const char *master_emu_path(const master_emu_t *e)
{
    return e->path;
}

