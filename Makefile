# slurry-cosim: the two commands of the README, and what they need.
#   make run   - build, then the main job (configs/quickstart.toml)
#   make test  - build, then every test (release mode: the tests simulate)
# Both first install what a fresh Debian machine lacks (libhdf5-dev, pkg-config).

CARGO ?= cargo
JOBS ?= 2
OUT ?= out/quickstart
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
SYSTEM_PACKAGES := libhdf5-dev pkg-config

.PHONY: deps build run test bench check-quickstart clean

deps:
	@missing=""; for p in $(SYSTEM_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi

build: deps
	$(CARGO) build --release -j$(JOBS)

run: build
	./target/release/slurry run configs/quickstart.toml --out $(OUT) --overwrite

test: build
	$(CARGO) test --release -j$(JOBS) --workspace

bench: build
	$(CARGO) bench -j$(JOBS) --workspace

check-quickstart: build
	./target/release/slurry check configs/quickstart.toml

clean:
	$(CARGO) clean
