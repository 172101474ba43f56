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
	liblcm-dev liblcm-bin libglib2.0-dev libopencv-dev libeigen3-dev \
	libosmesa6-dev libusb-1.0-0-dev libv4l-dev check libturbojpeg0-dev \
	libyaml-cpp-dev libsodium-dev umockdev libumockdev-dev liburdfdom-dev libtinyxml-dev \
	libegl-dev libegl-mesa0 libgl1-mesa-dri \
	libopencv-contrib-dev opencv-doc

.PHONY: all deps test test-asan soak demo bench asan clean compile_commands.json

all: deps $(BUILD)/build.ninja
	ninja -C $(BUILD) $(NINJA_OPT)
	@ln -sf $(BUILD)/compile_commands.json compile_commands.json

$(BUILD)/build.ninja: | deps
	cmake -S . -B $(BUILD) -G Ninja $(CMAKE_OPT)

compile_commands.json: all

# Installs only what is missing; quick (one dpkg-query) when everything is
# there, so every build runs it and a newly added package is never missed.
deps:
	@missing=$$(dpkg-query -W -f='$${Package} $${Status}\n' $(DEB_PACKAGES) 2>/dev/null \
		| awk '$$NF!="installed"{print $$1}'; \
		for p in $(DEB_PACKAGES); do dpkg-query -W $$p >/dev/null 2>&1 || echo $$p; done); \
	missing=$$(echo $$missing | tr ' ' '\n' | sort -u | tr '\n' ' '); \
	if [ -z "$$(echo $$missing | tr -d ' ')" ]; then echo "deps: all $(words $(DEB_PACKAGES)) Debian packages present"; exit 0; fi; \
	if [ "$$(id -u)" != 0 ]; then echo "deps: missing: $$missing"; \
		echo "deps: run as root: apt-get update && apt-get install -y $$missing"; exit 1; fi; \
	echo "deps: installing $$missing"; \
	apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing

test: all
	tests/run_all.sh $(BUILD)

# The transport test for 10 minutes instead of 30 s (DESIGN.md: 0 lost in 10 min).
soak: all
	TARS_TRANSPORT_SECONDS=600 TARS_SUITES=test_transport tests/run_all.sh $(BUILD)

asan:
	$(MAKE) --no-print-directory all BUILD=$(ASAN_DIR) CMAKE_OPT="-DCMAKE_BUILD_TYPE=Debug -DTARS_ASAN=ON"

test-asan: asan
	tests/run_all.sh $(ASAN_DIR)

demo: all
	firmware_shims/lab/demo.sh $(BUILD)

bench: all
	tests/bench/run_bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) compile_commands.json
