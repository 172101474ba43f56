#!/bin/sh
# Builds the reference firmware with Debian's gcc-arm-none-eabi (newlib
# nano for memcpy/memset only) and prints its size: `make firmware`.
#   build.sh OUT_DIR
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
out=${1:-build/firmware}
mkdir -p "$out"
cc=arm-none-eabi-gcc
command -v $cc >/dev/null || { echo "firmware: $cc not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi; make deps)"; exit 2; }
flags="-mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -std=c11 -ffunction-sections -fdata-sections
  -Wall -Wextra -Werror -Wshadow -Wno-unused-parameter -ffreestanding
  -I$here -I$here/.. -I$root/proto/wire"
# The library alone (what a lab links into its own firmware) ...
for f in "$root/proto/wire/wire_codec.c" "$root/proto/wire/wire_decoder.c" "$here/../ctrl.c"; do
    $cc $flags -c "$f" -o "$out/$(basename "${f%.c}").o"
done
arm-none-eabi-ar rcs "$out/libtars_ctrl.a" "$out/wire_codec.o" "$out/wire_decoder.o" "$out/ctrl.o"
# ... and the reference firmware around it.
$cc $flags -nostartfiles --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections \
    -T "$here/link.ld" -Wl,-Map="$out/tars_ctrl_fw.map" \
    "$here/startup.c" "$here/main.c" "$here/servo_hook.c" "$out/libtars_ctrl.a" \
    -o "$out/tars_ctrl_fw.elf"
arm-none-eabi-objcopy -O binary "$out/tars_ctrl_fw.elf" "$out/tars_ctrl_fw.bin"
# The same firmware for QEMU's netduinoplus2 (an STM32F405: USART2 and
# SysTick and TIM2 at the same addresses), which clocks the core at 168 MHz
# and its timers at 1 GHz: only CORE_HZ and TIMCLK_HZ differ. tests/test_controller.c runs it against tars-server.
$cc $flags -DCORE_HZ=168000000u -DTIMCLK_HZ=1000000000u -nostartfiles --specs=nano.specs --specs=nosys.specs \
    -Wl,--gc-sections -T "$here/link.ld" \
    "$here/startup.c" "$here/main.c" "$here/servo_hook.c" "$out/libtars_ctrl.a" \
    -o "$out/tars_ctrl_fw_qemu.elf"
echo "firmware: library (text data bss per object):"
arm-none-eabi-size "$out/libtars_ctrl.a" | sed 's/^/  /'
echo "firmware: reference firmware $out/tars_ctrl_fw.elf:"
arm-none-eabi-size "$out/tars_ctrl_fw.elf" | sed 's/^/  /'
