# The two commands of the README: `make demo` and `make test`. Both install
# the Debian packages that are missing (apt-get, as root or with sudo), build
# in Release, then run.
BUILD_DIR ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
APT_PACKAGES := cmake g++ make pkg-config ccache libeigen3-dev nlohmann-json3-dev libcli11-dev \
                libgtest-dev libgmock-dev libpng-dev liblzf-dev python3 wordnet-base libpcre2-dev libopenblas-dev \
                libcurl4-openssl-dev libssl-dev libcpp-httplib-dev
# Only for `make test`: the headless browser that checks the map page and the report.
TEST_PACKAGES := chromium
# Only for `make bench`: the peer that the benchmarks compare against.
BENCH_PACKAGES := python3-open3d python3-numpy
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: all deps bench-deps build demo test bench clean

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

demo: build
	./$(BUILD_DIR)/openplace demo

test: build
	$(call install_missing,$(TEST_PACKAGES))
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: bench-deps build
	/usr/bin/python3 bench/foundation_bench.py --build $(BUILD_DIR)
	/usr/bin/python3 bench/segment_speed.py --build $(BUILD_DIR)
	./$(BUILD_DIR)/bench/openplace_segment_bench synthetic
	./$(BUILD_DIR)/bench/openplace_segment_bench ipa

clean:
	rm -rf $(BUILD_DIR)
