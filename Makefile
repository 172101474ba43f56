# TARS top-level Makefile: the contract of DESIGN.md's make targets.
# It drives CMake + Ninja (docs/build.md says why); build trees:
#   build/        default (RelWithDebInfo), binaries in build/bin, libs in build/lib
#   build/asan/   AddressSanitizer + UBSan variant (make asan, make test-asan)

BUILD     ?= build
ASAN_DIR  := $(BUILD)/asan
CMAKE_OPT ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo
NINJA_OPT ?=

# Debian 12 packages the project needs (tools/run-time and -dev).
DEB_PACKAGES := build-essential cmake ninja-build pkg-config iproute2 util-linux \
	python3-pip libglib2.0-dev libopencv-dev libeigen3-dev \
	libosmesa6-dev libusb-1.0-0-dev libv4l-dev check libturbojpeg0-dev \
	libyaml-cpp-dev libsodium-dev umockdev libumockdev-dev liburdfdom-dev libtinyxml-dev \
	libegl-dev libegl-mesa0 libgl1-mesa-dri clang libclang-rt-14-dev \
	clang-format libsdl2-dev libimgui-dev xvfb xauth xdotool x11-utils imagemagick fonts-dejavu-core \
	gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm udev \
	libopencv-contrib-dev opencv-doc

# LCM 1.5.3 from the registry's wheel, not Debian's 1.3.1 (whose fragment
# check wraps in 32 bits: two datagrams overwrite the heap). Pinned by
# version and sha256; unpacked into the build tree only (docs/build.md).
LCM_VERSION := 1.5.3
LCM_WHEEL   := lcm-1.5.3-cp311-cp311-manylinux_2_28_x86_64.whl
LCM_SHA256  := 1d4eb1e1a3fe20242a7149d6d56192f652d25701feae18d9774b4f69f10ef445
LCM_ROOT    := build/third_party/lcm-$(LCM_VERSION)

FUZZ_DIR     ?= $(BUILD)/fuzz
FUZZ_SECONDS ?= 60
SOAK_S       ?= 120

.PHONY: all deps deps-debian deps-lcm fuzz test test-asan test-asan-safety soak soak-transport demo bench teleop-experiment asan clean compile_commands.json \
	install deb test-deb test-systemd firmware spy-jar

# make install PREFIX=/usr [DESTDIR=/tmp/stage]: binaries, docs, /etc/tars,
# udev rules, sysctl.d, systemd units (docs/bring-up.md). FHS: /etc for
# PREFIX=/usr, /etc/opt/... for /opt, PREFIX/etc otherwise.
PREFIX ?= /usr/local

all: deps $(BUILD)/build.ninja
	ninja -C $(BUILD) $(NINJA_OPT)
	@ln -sf $(BUILD)/compile_commands.json compile_commands.json

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja -DTARS_LCM_ROOT=$(abspath $(LCM_ROOT)) $(CMAKE_OPT)

compile_commands.json: all

deps: deps-debian deps-lcm

# Installs only what is missing; quick (one dpkg-query) when everything is
# there, so every build runs it and a newly added package is never missed.
deps-debian:
	@missing=$$(dpkg-query -W -f='$${Package} $${Status}\n' $(DEB_PACKAGES) 2>/dev/null \
		| awk '$$NF!="installed"{print $$1}'; \
		for p in $(DEB_PACKAGES); do dpkg-query -W $$p >/dev/null 2>&1 || echo $$p; done); \
	missing=$$(echo $$missing | tr ' ' '\n' | sort -u | tr '\n' ' '); \
	if [ -z "$$(echo $$missing | tr -d ' ')" ]; then echo "deps: all $(words $(DEB_PACKAGES)) Debian packages present"; exit 0; fi; \
	if [ "$$(id -u)" != 0 ]; then echo "deps: missing: $$missing"; \
		echo "deps: run as root: apt-get update && apt-get install -y $$missing"; exit 1; fi; \
	echo "deps: installing $$missing"; \
	apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing

# The wheel's file is fixed by its tags (not by the pip's own Python), pip
# checks the hash (--require-hashes) and we check it once more before
# unpacking. Nothing is installed: the wheel is only a zip we take the C SDK
# from. Quick when $(LCM_ROOT)/.sha256 already names the pinned wheel.
deps-lcm: deps-debian
	@if [ "$$(cat $(LCM_ROOT)/.sha256 2>/dev/null)" = "$(LCM_SHA256)" ]; then \
		echo "deps: LCM $(LCM_VERSION) in $(LCM_ROOT)"; exit 0; fi; \
	set -e; dl=$(dir $(LCM_ROOT))download; rm -rf $(LCM_ROOT) $(LCM_ROOT).tmp $$dl; mkdir -p $$dl; \
	echo "lcm==$(LCM_VERSION) --hash=sha256:$(LCM_SHA256)" > $$dl/requirements.txt; \
	echo "deps: fetching LCM $(LCM_VERSION) ($(LCM_WHEEL))"; \
	python3 -m pip download -q --no-deps --require-hashes --only-binary=:all: \
		--platform manylinux_2_28_x86_64 --python-version 3.11 --implementation cp --abi cp311 \
		-r $$dl/requirements.txt -d $$dl; \
	echo "$(LCM_SHA256)  $$dl/$(LCM_WHEEL)" | sha256sum -c --quiet; \
	python3 -m zipfile -e $$dl/$(LCM_WHEEL) $(LCM_ROOT).tmp; \
	chmod +x $(LCM_ROOT).tmp/bin/*; \
	$(LCM_ROOT).tmp/bin/lcm-gen --version | grep -q "$(LCM_VERSION)"; \
	echo "$(LCM_SHA256)" > $(LCM_ROOT).tmp/.sha256; \
	mv $(LCM_ROOT).tmp $(LCM_ROOT); rm -rf $$dl; \
	echo "deps: LCM $(LCM_VERSION) unpacked into $(LCM_ROOT)"

test: all firmware
	tests/run_all.sh $(BUILD)

install: all
	cmake -S . -B $(BUILD) -DCMAKE_INSTALL_PREFIX=$(PREFIX) >/dev/null
	DESTDIR=$(DESTDIR) cmake --install $(BUILD)

# One Debian package for a lab PC (CPack): build/deb/tars_*.deb.
deb: all
	cmake -S . -B $(BUILD) -DCMAKE_INSTALL_PREFIX=/usr >/dev/null
	cd $(BUILD) && cpack --config CPackConfig.cmake
	@ls -l $(BUILD)/deb/*.deb

# Installs the package for real (dpkg -i), smoke-runs the installed tools,
# removes it again. Root only; not part of make test (it changes the machine).
test-deb: deb
	tests/deb/test_deb.sh $(BUILD)

# The installed units under a real systemd (PID 1 of private namespaces, on
# an overlay of /: the machine is not changed). Root only; not in make test.
test-systemd: deb
	tests/deb/test_systemd.sh $(BUILD)

# The controller's reference firmware for Cortex-M, with its size (docs/controller.md).
firmware:
	firmware_shims/controller/cortex_m/build.sh $(BUILD)/firmware

# lcm-spy that decodes TARS types (docs/lcm_tools.md): build/java/tars_types.jar,
# checked by starting lcm-spy on a virtual display.
spy-jar:
	proto/spy_jar.sh $(BUILD) --check

# The robot site under camera faults, serial noise and unplugs, with plans in
# a loop, for SOAK_S seconds (hours if you like); reports pairs lost, plans
# without a final status, and RSS/fd/thread growth (docs/safety.md, "Soak").
soak: all
	tests/soak/run_soak.sh $(BUILD) $(SOAK_S)

# The transport test for 10 minutes instead of 30 s (DESIGN.md: 0 lost in 10 min).
soak-transport: all
	TARS_TRANSPORT_SECONDS=600 TARS_TRANSPORT_ZERO=1 TARS_SUITES=test_transport tests/run_all.sh $(BUILD)

asan:
	$(MAKE) --no-print-directory all BUILD=$(ASAN_DIR) CMAKE_OPT="-DCMAKE_BUILD_TYPE=Debug -DTARS_ASAN=ON"

test-asan: asan
	tests/run_all.sh $(ASAN_DIR)

# The safety-critical suites (plan validation, signing, the executor and
# the teleop stream, the command socket, STOP retry, the serial link and its
# codec) under ASan + UBSan, building only what they need: the part of
# test-asan .ci/run can afford (docs/safety.md, "Sanitizers"). The suites
# that run the PUMA emulator and the server as processes (test_robot_faults,
# test_exec_e2e, test_teleop_e2e) pass under ASan but miss their deadlines
# at load 10, 2-3x slower (the link's 50 ms state timeout, heartbeats): they
# stay in the full test-asan.
ASAN_SAFETY_SUITES := test_plan test_auth test_auth_log test_exec test_stream test_exec_control \
	test_cmd_rx test_wire test_serial test_robot_link test_proto_golden test_checked_sub test_lcm_frag
test-asan-safety: deps
	@[ -f $(ASAN_DIR)/build.ninja ] || cmake -S . -B $(ASAN_DIR) -G Ninja \
		-DTARS_LCM_ROOT=$(abspath $(LCM_ROOT)) -DCMAKE_BUILD_TYPE=Debug -DTARS_ASAN=ON \
		$(filter -DCMAKE_%_LAUNCHER=% -DTARS_DEBUG_INFO=%,$(CMAKE_OPT))
	ninja -C $(ASAN_DIR) $(NINJA_OPT) $(ASAN_SAFETY_SUITES)
	TARS_SUITES="$(ASAN_SAFETY_SUITES)" tests/run_all.sh $(ASAN_DIR)

# libFuzzer targets (Debian's clang) in their own tree, each run for
# FUZZ_SECONDS; crash files are kept in $(FUZZ_DIR)/crashes/ (docs/safety.md).
fuzz: deps
	@[ -f $(FUZZ_DIR)/build.ninja ] || CC=clang CXX=clang++ cmake -S . -B $(FUZZ_DIR) -G Ninja \
		-DCMAKE_BUILD_TYPE=RelWithDebInfo -DTARS_FUZZ=ON -DTARS_LCM_ROOT=$(abspath $(LCM_ROOT)) \
		$(filter -DCMAKE_%_LAUNCHER=% -DTARS_DEBUG_INFO=%,$(CMAKE_OPT))
	ninja -C $(FUZZ_DIR) $(NINJA_OPT) $$(cat $(FUZZ_DIR)/tests/fuzzers.txt)
	tests/fuzz/run_fuzz.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

demo: all
	firmware_shims/lab/demo.sh $(BUILD)

bench: all
	tests/bench/run_bench.sh $(BUILD)

# The delay experiment of docs/latency.md (direct teleoperation against
# plan-then-execute at 0..4 s through tars-netem); minutes, not a bench metric.
teleop-experiment: all
	tests/bench/teleop_experiment.sh $(BUILD) "$(or $(SEEDS),1 2)"

clean:
	rm -rf $(BUILD) compile_commands.json
