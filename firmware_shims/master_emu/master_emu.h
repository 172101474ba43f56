/* The emulated master-arm DAQ board on a real API: an emulated usbfs device
 * (umockdev) that the unmodified libusb of the server talks to, or a
 * pseudo-terminal speaking the serial variant. docs/master_arm.md explains
 * the choice.
 *
 * USB: the process that creates the emulator must itself run under
 * libumockdev-preload (umockdev-wrapper, or LD_PRELOAD): umockdev serves the
 * ioctls of every preloaded process from a thread of the process that owns
 * the testbed, and that process sees the emulated /sys and /dev too. Child
 * processes inherit both through UMOCKDEV_DIR and LD_PRELOAD.
 *
 *   char err[256];
 *   emu_board_config_t bc; emu_board_config_default(&bc);
 *   master_emu_t *e = master_emu_usb_create(&bc, 0x1209, 0x0001, "EMU0001", err, sizeof err);
 *   master_t *m = master_create("usb:1209:0001", &calib, err, sizeof err);
 *   emu_board_inject(master_emu_board(e), EMU_FAULT_UNPLUG);
 */
#ifndef TARS_MASTER_EMU_H
#define TARS_MASTER_EMU_H

#include <stddef.h>
#include <stdint.h>

#include "emu_board.h"

typedef struct master_emu master_emu_t;

/* Emulated USB device 001/002 with the given ids and serial string. NULL
 * with a reason in err (e.g. not running under umockdev). */
master_emu_t *master_emu_usb_create(const emu_board_config_t *bc, uint16_t vid, uint16_t pid,
                                    const char *serial, char *err, size_t errlen);

/* The serial variant: a pty whose slave the server opens. A thread writes
 * every packet as one COBS frame. EMU_FAULT_UNPLUG stops the writes, like
 * an unplugged USB-serial adapter whose node vanished. */
master_emu_t *master_emu_serial_create(const emu_board_config_t *bc, char *err, size_t errlen);

void master_emu_destroy(master_emu_t *e);

emu_board_t *master_emu_board(master_emu_t *e);
/* "/dev/bus/usb/001/002" or the pty slave "/dev/pts/N". */
const char *master_emu_path(const master_emu_t *e);

#endif
