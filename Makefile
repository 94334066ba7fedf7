# airpuppet — two commands set everything up on a fresh Debian/Ubuntu machine:
#   make run    install missing system packages, build, open the editor on the built-in rig and demo take
#   make test   install what the tests need, run every check and test
# Everything else here is a step of those two.

CARGO ?= cargo
# Runtime: the Vulkan loader and Mesa's software driver (lavapipe) for machines without a GPU,
# and the OpenXR loader for `airpuppet vr` (the headset's runtime comes with the headset).
RUN_PKGS  := libvulkan1 mesa-vulkan-drivers libxkbcommon-x11-0 libx11-xcb1 libopenxr-loader1
# Tests: validation layers (Vulkan and OpenXR), a virtual X server, vkcube for the renderer
# benchmark.
TEST_PKGS := $(RUN_PKGS) vulkan-validationlayers openxr-layer-corevalidation vulkan-tools xvfb xauth

.PHONY: run test deps-run deps-test build check fmt clippy unit demo bench fuzz screenshots screenshots-check

# Installs the Debian packages in $(1) that are missing, when we may (root or sudo).
define apt_install
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else SUDO="none"; fi; \
	  if [ "$$SUDO" = none ] || ! command -v apt-get >/dev/null 2>&1; then \
	    echo "note: please install:$$missing (no apt-get/root here)"; \
	  else \
	    echo "installing:$$missing"; \
	    $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	  fi; \
	fi
endef

deps-run:
	$(call apt_install,$(RUN_PKGS))

deps-test:
	$(call apt_install,$(TEST_PKGS))
	@if command -v npm >/dev/null 2>&1; then \
	  npm install --no-save --silent --prefix target/npm gltf-validator || echo "note: npm could not install gltf-validator; its test will skip"; \
	else echo "note: no npm here; the glTF validator test will skip"; fi
	@if command -v python3 >/dev/null 2>&1 && ! python3 -c "import bvh" 2>/dev/null; then \
	  python3 -m pip install --quiet --user bvh 2>/dev/null || python3 -m pip install --quiet --user --break-system-packages bvh 2>/dev/null || echo "note: pip could not install bvh; its test will skip"; \
	fi

build:
	$(CARGO) build --release --locked

run: deps-run build
	./target/release/airpuppet

fmt:
	$(CARGO) fmt --check

clippy:
	$(CARGO) clippy --locked --workspace --all-targets -- -D warnings

# Every test, with the Vulkan validation layer forced on; windows go to a virtual X server.
unit:
	AIRPUPPET_VALIDATION=1 xvfb-run -a -s "-screen 0 1920x1080x24" $(CARGO) test --locked --workspace

test: deps-test fmt clippy unit screenshots-check

# The user guide's pictures (docs/guide.md): the real editor driven by tools/screenshots/*.script,
# `render`, and the plots of docs/data/*.csv, into docs/images/. Uses the test build's binaries.
screenshots:
	$(CARGO) test --locked --workspace --no-run
	tools/screenshots.sh

# The same into a temporary folder: fails only when a scripted step fails (pixels may differ).
screenshots-check:
	@dir=$$(mktemp -d) && SCREENSHOTS_OUT=$$dir tools/screenshots.sh; rc=$$?; rm -rf "$$dir"; exit $$rc

# Regenerates the committed demo take.
demo:
	$(CARGO) run --release --locked -- take demo --out recordings/demo.take.json

bench:
	$(CARGO) bench --locked

# Coverage-guided fuzzing of the parsers (needs cargo-fuzz; SECS per target, default 60).
fuzz:
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked
	cd fuzz && for t in take_file log_file; do RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run $$t -- -max_total_time=$${SECS:-60} || exit 1; done
