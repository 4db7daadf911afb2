# The two commands of the README, and the steps they are made of.
#   make demo   install what is missing, build, run the main job
#   make test   install what is missing, build, run the whole test suite
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps configure build test test-isa test-sanitize fuzz demo bench bench-compare clean

deps:
	@scripts/install-deps

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The whole suite built for another instruction set (a CMakePresets.json preset, in
# build-$(ARCH)/): x86-64-v3 (AVX2 + FMA, most CPUs people train on) or x86-64 (SSE2).
# On an AVX-512 machine this is how the AVX2 paths get tested. docs/building.md, "Builds".
ARCH ?= x86-64-v3
test-isa: deps
	@cmake --preset $(ARCH) >/dev/null
	@cmake --build build-$(ARCH) -j $(JOBS)
	@cd build-$(ARCH) && ctest --output-on-failure -j $(JOBS)

# The unit tests under AddressSanitizer + UBSan (CMakePresets.json asan-ubsan, build-asan/),
# and the libFuzzer targets of tests/fuzz for FUZZ_SECONDS (60) each (clang, build-fuzz/).
# docs/building.md, "Sanitizers and fuzzing".
test-sanitize:
	@JOBS=$(JOBS) scripts/test-sanitize

fuzz:
	@JOBS=$(JOBS) scripts/fuzz-ci

demo: build
	@$(BUILD)/train/mograd repro --quick --out demo/

bench: build
	@scripts/install-deps bench
	@bench/compare_pytorch.py $(BUILD)/bench/mograd_bench

# The three models' training steps and inferences beside their PyTorch twins, at 1 and 2
# threads, against issue 8's targets and the GEMM peak; appends the table to bench/RESULTS.md.
# 5-10 minutes; `make bench-compare COMPARE_FLAGS=--quick` about 3. It needs the mograd program only.
COMPARE_FLAGS ?=
bench-compare: configure
	@cmake --build $(BUILD) -j $(JOBS) --target mograd
	@scripts/install-deps bench
	@bench/compare_models.py --mograd $(BUILD)/train/mograd $(COMPARE_FLAGS) \
	  --command "make bench-compare$(if $(filter-out build,$(BUILD)), BUILD=$(BUILD))$(if $(COMPARE_FLAGS), COMPARE_FLAGS='$(COMPARE_FLAGS)')"

clean:
	@rm -rf $(BUILD)
