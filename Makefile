# Kire — the two commands a user needs:
#   make demo   set up, build, and run the main job on the built-in input
#   make test   set up, build, and run the test suite
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: all setup setup-tests build demo test bench bench-truth asan install addon clean

all: build

setup:
	@scripts/setup.sh

build: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j$(JOBS)

demo: build
	@scripts/demo.sh $(BUILD)

setup-tests:
	@scripts/setup.sh --tests

test: build setup-tests
	@cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	@$(BUILD)/kire_bench
	@echo
	@$(BUILD)/kire_bench_emphasis
	@echo
	@$(BUILD)/kire_bench_snap
	@echo
	@$(BUILD)/kire_bench_solve
	@echo
	@$(BUILD)/kire_bench_silhouette
	@echo
	@bench/bench_convert.sh $(BUILD)

bench-truth: build
	@bench/bench_truth.sh $(BUILD) bench-truth.json

# Installs kire, libkire (.so and .a), kire.h, kire.pc, kire.1 and the models under PREFIX.
PREFIX ?= /usr/local
install: build
	@cmake --install $(BUILD) --prefix $(PREFIX)

# The Blender add-on as a zip, with libkire.so inside (Edit > Preferences > Add-ons > Install).
addon: build
	@scripts/blender_addon_zip.sh $(BUILD)/kire_blender.zip $(BUILD)/libkire.so

asan: setup
	@cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DKIRE_SANITIZE=ON >/dev/null
	@cmake --build build-asan -j$(JOBS)
	@cd build-asan && LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp ctest --output-on-failure -j$(JOBS)

clean:
	rm -rf $(BUILD) build-asan
