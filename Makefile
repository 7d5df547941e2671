# The two set-up commands of the README:
#   make demo   installs what is missing, builds, runs the main job on the shipped data
#   make test   installs what is missing, builds, runs the whole test suite
# and, for CI: make test-sanitize (ASan + UBSan), make fuzz (libFuzzer, when clang is there).
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: all deps test-deps build demo test test-sanitize fuzz install clean

all: build

deps:
	scripts/install-deps

test-deps:
	scripts/install-deps --test

build: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	scripts/demo $(BUILD)

test: test-deps build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-sanitize: test-deps
	cmake -S . -B $(BUILD)-sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DRTW_SANITIZE=ON \
	  -DRTW_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS=-O1
	cmake --build $(BUILD)-sanitize -j $(JOBS)
	cd $(BUILD)-sanitize && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -LE "slow|install|memory"

fuzz: test-deps
	scripts/fuzz $(BUILD)-fuzz

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

clean:
	rm -rf $(BUILD) $(BUILD)-sanitize $(BUILD)-fuzz
