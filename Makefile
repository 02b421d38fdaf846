# The two commands of the README: `make demo` and `make test`. Both install
# the Debian packages that are missing (apt-get, as root or with sudo), build
# in Release, then run.
BUILD_DIR ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
APT_PACKAGES := cmake g++ make pkg-config ccache libeigen3-dev nlohmann-json3-dev libcli11-dev \
                libgtest-dev libgmock-dev libpng-dev liblzf-dev python3 wordnet-base libpcre2-dev libopenblas-dev \
                libcurl4-openssl-dev libssl-dev libcpp-httplib-dev \
                python3-dev python3-numpy pybind11-dev python3-pytest
# Only for `make test`: the headless browser that checks the map page and the report.
TEST_PACKAGES := chromium
# Only for `make fuzz`: clang's libFuzzer runtime.
FUZZ_PACKAGES := clang libclang-rt-14-dev
# Only for `make bench`: the peer that the benchmarks compare against.
BENCH_PACKAGES := python3-open3d python3-numpy
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: all deps bench-deps build python demo test test-sanitize test-tsan fuzz bench clean

all: build

define install_missing
	@missing=""; for p in $(1); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi
endef

deps:
	$(call install_missing,$(APT_PACKAGES))

bench-deps: deps
	$(call install_missing,$(BENCH_PACKAGES))

build: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD_DIR) -j$(JOBS)

# The Python module in the build tree: PYTHONPATH=build/python /usr/bin/python3 -c "import openplace"
# (docs/PYTHON.md). `make build` makes it too where python3-dev, NumPy and pybind11 are installed.
python: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release -DOPENPLACE_PYTHON=ON
	cmake --build $(BUILD_DIR) -j$(JOBS) --target python

demo: build
	./$(BUILD_DIR)/openplace demo

test: build
	$(call install_missing,$(TEST_PACKAGES))
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer
# (SANITIZE=thread for ThreadSanitizer), in its own build folder. A report
# fails the test that caused it. CI runs it after `make test`.
SANITIZE ?= address,undefined
SANITIZE_DIR ?= build-$(subst $(comma),-,$(SANITIZE))
comma := ,
test-sanitize: deps
	$(call install_missing,$(TEST_PACKAGES))
	cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g1 -DNDEBUG" \
	  -DOPENPLACE_SANITIZE=$(SANITIZE) -DOPENPLACE_BUILD_BENCH=OFF
	cmake --build $(SANITIZE_DIR) -j$(JOBS)
	$(SANITIZE_ENV) ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 TSAN_OPTIONS="halt_on_error=1 suppressions=$(CURDIR)/tests/tsan.supp" \
	  ctest --test-dir $(SANITIZE_DIR) --output-on-failure -j$(JOBS) $(if $(SANITIZE_TESTS),-R '$(SANITIZE_TESTS)')

# ThreadSanitizer on the tests that run threads (the parallel-for, synth, segment, snap, CLIP, the server).
# OpenBLAS runs in the calling thread: Debian's library and its thread pool are not instrumented, so TSan
# cannot see the pool's synchronisation and reports every sgemm the region network runs as a race.
TSAN_TESTS := ParallelFor|WorkerTeam|Synth|Segment|Floors|Maps|Snap|Render|Cameras|ClipFixtures|Serve
test-tsan:
	$(MAKE) test-sanitize SANITIZE=thread SANITIZE_TESTS='$(TSAN_TESTS)' SANITIZE_ENV=OPENBLAS_NUM_THREADS=1

# Every fuzz target under libFuzzer for FUZZ_SECONDS each (bench/fuzz.sh).
FUZZ_SECONDS ?= 600
fuzz: deps
	$(call install_missing,$(FUZZ_PACKAGES))
	sh bench/fuzz.sh $(FUZZ_SECONDS)

bench: bench-deps build
	/usr/bin/python3 bench/foundation_bench.py --build $(BUILD_DIR)
	/usr/bin/python3 bench/segment_speed.py --build $(BUILD_DIR)
	./$(BUILD_DIR)/bench/openplace_segment_bench synthetic
	./$(BUILD_DIR)/bench/openplace_segment_bench ipa
	OPENBLAS_NUM_THREADS=1 ./$(BUILD_DIR)/bench/openplace_region_net_bench

clean:
	rm -rf $(BUILD_DIR)
