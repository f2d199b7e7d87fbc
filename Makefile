# uwmp — real-time motion planner for an underwater manipulator.
#
#   make            build the libraries and programs under build/
#   make test       install what is missing, build, run every test
#   make demo       install what is missing, build, run the Table I loop over LCM, draw it (build/demo/)
#   make replan-latency  the moving-obstacle replan over LCM, REPLAN_RUNS=15 times, median (issue 13)
#   make venv       the Python tools' venv at build/venv (pinned tools/requirements.txt)
#   make install    PREFIX=/usr/local DESTDIR= (programs, libraries, headers, uwmp.pc, man pages, docs,
#                   LCM types, peers under libexec/uwmp/, uwmpd.service)
#   make deb        a Debian package (dpkg-deb) of the same staged install, build/deb/
#   make lint       clang-tidy and cppcheck over src/ (.clang-tidy, tools/cppcheck.supp)
#   make format     clang-format -i over src/ include/ tests/ fuzz/ (.clang-format); make format-check
#   make clean
#
# Knobs: DEBUG=1 (no optimisation), SANITIZE=address,undefined (objects go
# to build/sanitize/), V=1 (echo commands).

DEBUG ?= 0
SANITIZE ?=
PREFIX ?= /usr/local
DESTDIR ?=
PYTHON ?= python3

ifeq ($(SANITIZE),)
BUILD ?= build
else
BUILD ?= build/sanitize
endif
OBJ := $(BUILD)/obj
BIN := $(BUILD)/bin
LIB := $(BUILD)/lib
VENV := build/venv

ifeq ($(V),1)
Q :=
else
Q := @
endif

# ---- libraries, found through pkg-config -----------------------------------
PKGS := eigen3 ccd cmocka lcm
deb_eigen3 := libeigen3-dev
deb_ccd := libccd-dev
deb_cmocka := libcmocka-dev
deb_lcm := liblcm-dev libglib2.0-dev
HAVE_PKG_CONFIG := $(shell command -v pkg-config >/dev/null 2>&1 && echo yes)
MISSING := $(strip $(if $(HAVE_PKG_CONFIG),$(foreach p,$(PKGS),$(if $(shell pkg-config --exists $(p) && echo y),,$(p))),pkg-config))
# Dependency headers come in as system headers (-isystem), so that -Werror
# covers our code only (Eigen's AVX-512 headers under -march=native).
pkg_cflags = $(if $(HAVE_PKG_CONFIG),$(patsubst -I%,-isystem %,$(shell pkg-config --cflags $(1) 2>/dev/null)))
pkg_libs = $(if $(HAVE_PKG_CONFIG),$(shell pkg-config --libs $(1) 2>/dev/null))

# ---- flags -------------------------------------------------------------------
WARN := -Wall -Wextra -Wpedantic -Werror
ifeq ($(DEBUG),1)
OPT ?= -O0 -g3
else
OPT ?= -O2 -g
endif
ifneq ($(SANITIZE),)
OPT += -fsanitize=$(SANITIZE) -fno-omit-frame-pointer -fno-sanitize-recover=all
LDSAN := -fsanitize=$(SANITIZE)
endif
DEPFLAGS = -MMD -MP
# One source of the version: the VERSION file -> $(BUILD)/gen/version_gen.h
# (uwmp_version()), uwmp.pc, the man pages and the Debian package.
VERSION := $(shell cat VERSION)
GEN := $(BUILD)/gen
VERSION_H := $(GEN)/version_gen.h
override CPPFLAGS += -Iinclude -I$(GEN) # kept when CPPFLAGS=-D... is given (config.h)
# No floating-point contraction (FMA), whatever the compiler's default:
# gcc keeps it off under -std=c11, clang does not, and with -march=native
# clang's FMAs changed Table I's plan in the last bits (tests/test_builds.sh).
FPFLAGS := -ffp-contract=off
CFLAGS += -std=c11 $(WARN) $(FPFLAGS) $(OPT)
CXXFLAGS += -std=c++17 $(WARN) $(FPFLAGS) $(OPT) -fno-exceptions -fno-rtti
# Programs and tests may use POSIX (clocks, getopt); the core may not.
POSIX := -D_POSIX_C_SOURCE=200809L

# ---- sources -------------------------------------------------------------------
CORE_C := $(sort $(wildcard src/core/*.c))
CORE_CXX := $(sort $(wildcard src/linalg/*.cpp))
IO_C := $(sort $(wildcard src/io/*.c))
CLI_UTIL_C := $(sort $(wildcard src/cli/util_*.c))
BENCH_C := $(sort $(wildcard src/cli/bench_*.c))
TEST_C := $(sort $(wildcard tests/test_*.c))
TEST_SUPPORT_C := $(sort $(wildcard tests/support/*.c))

PROGRAMS := uwmp-plan uwmp-bench uwmp-arm uwmpd
PROGRAM_BINS := $(addprefix $(BIN)/,$(PROGRAMS))
TEST_BINS := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_C))

CORE_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(CORE_C)) $(patsubst %.cpp,$(OBJ)/%.o,$(CORE_CXX))
IO_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(IO_C))
CLI_UTIL_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(CLI_UTIL_C))
BENCH_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(BENCH_C))
TEST_SUPPORT_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(TEST_SUPPORT_C))

LIBCORE := $(LIB)/libuwmp.a
LIBIO := $(LIB)/libuwmp_io.a
LDLIBS_CORE := $(call pkg_libs,ccd) -lm

# ---- top-level targets ---------------------------------------------------------
.PHONY: replan-latency all test demo deps venv test-venv install clean check-libs run-tests check-nomalloc check-footprint help
all: $(LIBCORE) $(LIBIO) $(PROGRAM_BINS) $(TEST_BINS)

help:
	@sed -n '3,13p' Makefile

# `make test` and `make demo` install what is missing first, then build in
# a fresh make that sees the newly installed libraries.
deps:
	$(Q)tools/install-deps.sh

test: deps
	$(Q)$(MAKE) --no-print-directory run-tests

# The demo runs the whole loop over LCM on Table I (tools/demo.sh): uwmpd,
# the mock vehicle controller (scene, request, execution, a moving obstacle
# and the replan), and the paper's Fig. 11 and 12 (and the motion as a GIF)
# of the trajectory the daemon sent, under build/demo/. Nothing is left running.
DEMO := build/demo
demo: deps
	$(Q)$(MAKE) --no-print-directory $(PROGRAM_BINS) venv lcm-python
	$(Q)$(BIN)/uwmp-plan --summary tools/scenes/table1.problem
	$(Q)DEMO=$(DEMO) tools/netns.sh tools/demo.sh tools/scenes/table1.problem

# The C tests, then tools/plot_plan.py's test, which needs build/venv. When
# the venv cannot be built the C tests still run, and the plot test fails
# saying why (it does not skip).
run-tests: $(TEST_BINS) check-nomalloc check-footprint $(PROGRAM_BINS) test-venv
	$(Q)UWMP_BUILD=$(BUILD) UWMP_SANITIZE=$(SANITIZE) tools/run-tests.sh $(TEST_BINS) tests/test_cli.sh tests/test_plot_plan.sh \
	  tests/test_fuzz_regressions.sh tests/test_replay.sh tests/test_install.sh tests/test_readme.sh

test-venv:
	$(Q)$(MAKE) --no-print-directory -s venv || \
	  echo "run-tests: could not build $(VENV) (\`make venv\` failed above); tests/test_plot_plan.sh will fail" >&2

# The core never allocates: no object of the core library may reference an
# allocator (OSQP's embedded rule, made a check).
ALLOCATORS := malloc calloc realloc free aligned_alloc posix_memalign strdup strndup \
              _Znwm _Znam _ZdlPv _ZdaPv _ZdlPvm _ZdaPvm _ZnwmSt11align_val_t _ZnamSt11align_val_t \
              _ZdlPvSt11align_val_t _ZdaPvSt11align_val_t _ZdlPvmSt11align_val_t _ZdaPvmSt11align_val_t \
              _ZnwmRKSt9nothrow_t _ZnamRKSt9nothrow_t
check-nomalloc: $(LIBCORE)
	$(Q)bad=$$(nm -u $(LIBCORE) | awk '{print $$NF}' | grep -xE '$(subst $(eval) ,|,$(strip $(ALLOCATORS)))' | sort -u); \
	if [ -n "$$bad" ]; then echo "check-nomalloc: the core references $$bad" >&2; exit 1; fi; \
	echo "check-nomalloc: the core library references no allocator"

# uwmpd's static memory (data + bss, from `size`) is within issue 13's
# 48 MiB at config.h's default capacities; a build given -DUWMP_... or a
# sanitizer (its shadow and redzones) says so and does not check.
UWMPD_STATIC_MAX_BYTES := 50331648
check-footprint: $(BIN)/uwmpd
	$(Q)n=$$(size $(BIN)/uwmpd | awk 'NR == 2 {print $$2 + $$3}'); \
	if [ -n "$(findstring -DUWMP_,$(CPPFLAGS))$(SANITIZE)" ]; then \
	  echo "check-footprint: uwmpd's data + bss $$n bytes (capacities or sanitizer changed: not checked)"; \
	elif [ "$$n" -gt $(UWMPD_STATIC_MAX_BYTES) ]; then \
	  echo "check-footprint: uwmpd's data + bss is $$n bytes, over $(UWMPD_STATIC_MAX_BYTES) (48 MiB, issue 13)" >&2; exit 1; \
	else echo "check-footprint: uwmpd's data + bss $$n bytes, within 48 MiB ($(UWMPD_STATIC_MAX_BYTES))"; fi

check-libs:
	$(Q)if [ -n "$(MISSING)" ]; then \
	  echo "uwmp: missing $(foreach p,$(MISSING),$(p) (install $(or $(deb_$(p)),$(p)))) — run tools/install-deps.sh" >&2; exit 1; fi

venv: $(VENV)/.stamp
$(VENV)/.stamp: tools/requirements.txt
	$(Q)test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(Q)$(VENV)/bin/pip install -q --disable-pip-version-check -r tools/requirements.txt
	$(Q)touch $@

clean:
	rm -rf build

# ---- rules -------------------------------------------------------------------------
$(OBJ)/src/core/%.o: src/core/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) $(call pkg_cflags,ccd) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(OBJ)/src/linalg/%.o: src/linalg/%.cpp | check-libs
	@mkdir -p $(@D)
	$(Q)$(CXX) $(CPPFLAGS) $(call pkg_cflags,eigen3) $(CXXFLAGS) $(DEPFLAGS) -c $< -o $@

$(OBJ)/src/io/%.o: src/io/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(OBJ)/src/cli/%.o: src/cli/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) $(POSIX) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(OBJ)/tests/%.o: tests/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/core -Itests $(POSIX) $(call pkg_cflags,cmocka) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(VERSION_H): VERSION
	@mkdir -p $(@D)
	$(Q)printf '#define UWMP_VERSION_STRING "%s"\n' "$(VERSION)" > $@
$(OBJ)/src/core/version.o: $(VERSION_H)

$(LIBCORE): $(CORE_OBJ)
	@mkdir -p $(@D)
	$(Q)rm -f $@ && ar rcs $@ $^

$(LIBIO): $(IO_OBJ)
	@mkdir -p $(@D)
	$(Q)rm -f $@ && ar rcs $@ $^

# Programs link with the C++ driver: the linalg shim is C++ (no exceptions).
$(BIN)/uwmp-plan: $(OBJ)/src/cli/uwmp_plan.o $(CLI_UTIL_OBJ) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(LDLIBS_CORE) -o $@

$(BIN)/uwmp-arm: $(OBJ)/src/cli/uwmp_arm.o $(CLI_UTIL_OBJ) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(LDLIBS_CORE) -o $@

$(BIN)/uwmp-bench: $(OBJ)/src/cli/uwmp_bench.o $(BENCH_OBJ) $(CLI_UTIL_OBJ) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(LDLIBS_CORE) -o $@

$(BUILD)/tests/%: $(OBJ)/tests/%.o $(TEST_SUPPORT_OBJ) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(call pkg_libs,cmocka) $(LDLIBS_CORE) -o $@

.SECONDARY:

# ==== LCM: message types, bridge, daemon (issue 6) =============================
# Owned by the daemon work; keep LCM rules inside this block.
#   lcm_types/uwmp/*.lcm  -> C in build/lcmgen/c (at build time, automatic), under
#                            the package name uwmp_lcm so the generated
#                            uwmp_lcm_scene_t does not collide with the core's
#                            uwmp_scene_t (LCM fingerprints ignore names: the
#                            bytes are those of package uwmp; src/lcm/bridge.h)
#   make lcm-python       -> build/lcmgen/python/uwmp/ (tools/mock_controller.py)
#   make lcm-java         -> build/lcmgen/uwmp_types.jar (lcm-spy)
#   make spy              lcm-spy with the uwmp types (needs a display)
#   make record           lcm-logger on the uwmp channels into build/logs/
#   make replay LOG=FILE  play its controller side into a fresh uwmpd, diff the replies (tools/replay.py)
LCM_GEN ?= lcm-gen
UWMP_PREFIX ?= UWMP_
LCM_DEFS := $(sort $(wildcard lcm_types/uwmp/*.lcm))
LCM_NAMES := $(basename $(notdir $(LCM_DEFS)))
LCMGEN := build/lcmgen
LCMGEN_STAMP := $(LCMGEN)/c/.stamp
LCMGEN_C := $(patsubst %,$(LCMGEN)/c/uwmp_lcm_%.c,$(LCM_NAMES))
LCMGEN_H := $(LCMGEN_C:.c=.h)
LCMGEN_OBJ := $(patsubst $(LCMGEN)/c/%.c,$(OBJ)/lcmgen/%.o,$(LCMGEN_C))
BRIDGE_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(sort $(wildcard src/lcm/*.c)))
LIBLCMBRIDGE := $(LIB)/libuwmp_lcm.a
LCM_TEST_C := $(sort $(wildcard tests/test_lcm_*.c))
LCM_TEST_OBJ := $(patsubst tests/%.c,$(OBJ)/tests/%.o,$(LCM_TEST_C))
LCM_TEST_BINS := $(patsubst tests/%.c,$(BUILD)/tests/%,$(LCM_TEST_C))
LCM_INC = -isystem $(LCMGEN)/c $(call pkg_cflags,lcm)
LCM_LDLIBS = $(call pkg_libs,lcm)

$(LCMGEN_STAMP): $(LCM_DEFS)
	@mkdir -p $(LCMGEN)/c/defs
	$(Q)for f in $(LCM_DEFS); do \
	  grep -qx 'package uwmp;' $$f || { echo "$$f: expected the line 'package uwmp;'" >&2; exit 1; }; \
	  sed 's/^package uwmp;$$/package uwmp_lcm;/' $$f > $(LCMGEN)/c/defs/$$(basename $$f); done
	$(Q)$(LCM_GEN) -c --c-cpath $(LCMGEN)/c --c-hpath $(LCMGEN)/c $(addprefix $(LCMGEN)/c/defs/,$(notdir $(LCM_DEFS)))
	@touch $@
$(LCMGEN_C) $(LCMGEN_H): $(LCMGEN_STAMP) ;

# Generated code is LCM's, not ours: built without our warning flags.
$(OBJ)/lcmgen/%.o: $(LCMGEN)/c/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) -I$(LCMGEN)/c $(call pkg_cflags,lcm) -std=c11 $(OPT) -w -c $< -o $@

$(OBJ)/src/lcm/%.o: src/lcm/%.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) $(LCM_INC) $(POSIX) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(LIBLCMBRIDGE): $(BRIDGE_OBJ) $(LCMGEN_OBJ)
	@mkdir -p $(@D)
	$(Q)rm -f $@ && ar rcs $@ $^

$(OBJ)/src/daemon/%.o: src/daemon/%.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/lcm -Isrc/cli $(LCM_INC) $(POSIX) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BIN)/uwmpd: $(OBJ)/src/daemon/uwmpd.o $(CLI_UTIL_OBJ) $(LIBLCMBRIDGE) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(LCM_LDLIBS) $(LDLIBS_CORE) -o $@

# tests/test_lcm_*.c: the bridge over memq://, and uwmpd end to end over udpm://.
$(LCM_TEST_OBJ): $(OBJ)/tests/%.o: tests/%.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/core -Isrc/lcm -Itests $(LCM_INC) $(POSIX) $(call pkg_cflags,cmocka) \
	  -DUWMP_TEST_UWMPD='"$(BIN)/uwmpd"' $(CFLAGS) $(DEPFLAGS) -c $< -o $@

# tests/support/lcm/: the one harness of the tests that run uwmpd over udpm (issue 14).
LCM_HARNESS_OBJ := $(patsubst %.c,$(OBJ)/%.o,$(sort $(wildcard tests/support/lcm/*.c)))
$(LCM_HARNESS_OBJ): $(OBJ)/tests/support/lcm/%.o: tests/support/lcm/%.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/core -Isrc/lcm -Itests $(LCM_INC) $(POSIX) $(call pkg_cflags,cmocka) \
	  -DUWMP_TEST_UWMPD='"$(BIN)/uwmpd"' $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(LCM_TEST_BINS): $(BUILD)/tests/%: $(OBJ)/tests/%.o $(TEST_SUPPORT_OBJ) $(LCM_HARNESS_OBJ) $(LIBLCMBRIDGE) $(LIBIO) $(LIBCORE) | $(BIN)/uwmpd
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(call pkg_libs,cmocka) $(LCM_LDLIBS) $(LDLIBS_CORE) -o $@

.PHONY: lcm-python lcm-java spy record replay
lcm-python: $(LCMGEN)/python/.stamp
$(LCMGEN)/python/.stamp: $(LCM_DEFS)
	@mkdir -p $(LCMGEN)/python
	$(Q)$(LCM_GEN) -p --ppath $(LCMGEN)/python $(LCM_DEFS)
	@touch $@

# javac needs lcm.jar: Debian's liblcm-java, or the one in the venv's lcm wheel.
lcm-java: $(LCMGEN)/uwmp_types.jar
$(LCMGEN)/uwmp_types.jar: $(LCM_DEFS) $(VENV)/.stamp
	@rm -rf $(LCMGEN)/java && mkdir -p $(LCMGEN)/java/src $(LCMGEN)/java/classes
	$(Q)$(LCM_GEN) -j --jpath $(LCMGEN)/java/src $(LCM_DEFS)
	$(Q)jar=$$(tools/lcm-spy.sh --lcm-jar) && \
	  javac -nowarn -cp "$$jar" -d $(LCMGEN)/java/classes $$(find $(LCMGEN)/java/src -name '*.java') && \
	  (cd $(LCMGEN)/java/classes && jar cf ../../uwmp_types.jar .)

spy: $(LCMGEN)/uwmp_types.jar
	tools/lcm-spy.sh

record:
	@mkdir -p build/logs
	lcm-logger -c '$(UWMP_PREFIX).*' -s build/logs/uwmp-%Y%m%d-%H%M%S.lcmlog

# make replay LOG=FILE [REPLAY_ARGS=...]: tools/replay.py: the log filtered to the
# controller's channels, played into a fresh uwmpd (in a private network
# namespace when the machine allows it), its replies diffed against the
# recorded ones, times aside; exit 1 on any difference.
REPLAY_ARGS ?=
# The moving-obstacle replan over LCM, REPLAN_RUNS times (issue 13), in a
# private network namespace: each scene-publish-to-reply time and the median.
REPLAN_RUNS ?= 15
replan-latency: deps
	$(Q)$(MAKE) --no-print-directory $(BIN)/uwmpd venv lcm-python
	$(Q)tools/netns.sh tools/replan-latency.sh $(REPLAN_RUNS)

replay: $(BIN)/uwmpd
	@test -n "$(LOG)" || { echo "usage: make replay LOG=build/logs/FILE.lcmlog [REPLAY_ARGS=...]" >&2; exit 2; }
	$(Q)$(MAKE) --no-print-directory venv lcm-python
	$(Q)tools/netns.sh $(VENV)/bin/python tools/replay.py $(REPLAY_ARGS) $(LOG)
# tests/test_replay.sh (in run-tests) records a session and replays it.
run-tests: lcm-python $(BIN)/uwmpd
# ==== end of the LCM block ==========================================================

# ---- benchmark peers (never needed by `make` or `make test`) -------------------
# `make bench-ik` installs KDL (Debian liborocos-kdl-dev), builds its peer and
# runs `uwmp-bench ik`, which finds the peer next to itself.
.PHONY: bench-ik
bench-ik:
	$(Q)UWMP_EXTRA_PKGS="liborocos-kdl-dev" tools/install-deps.sh
	$(Q)$(MAKE) --no-print-directory $(BIN)/uwmp-bench $(BIN)/uwmp-kdl-ik
	$(BIN)/uwmp-bench ik

$(BIN)/uwmp-kdl-ik: tools/peers/kdl_ik.cpp
	@mkdir -p $(@D)
	$(Q)$(CXX) -std=c++17 -O2 -Wall $(call pkg_cflags,orocos-kdl eigen3) $< $(call pkg_libs,orocos-kdl) -o $@

# ==== hardening: fuzz, valgrind, soak (issue 9) ===================================
# Owned by the hardening work; keep its rules inside this block.
#   make fuzz [FUZZ_SECONDS=60]   libFuzzer targets (clang, ASan+UBSan) under build/fuzz/,
#                                 each run for FUZZ_SECONDS on a corpus seeded from
#                                 tools/scenes (+ generated scenes, + encoded messages);
#                                 a crash leaves its input in build/fuzz/crash-*; copy it
#                                 to tests/fuzz-regressions/TARGET-NAME to make it a test
#   make fuzz-build               build them only
#   make fuzz-regress             replay tests/fuzz-regressions/* (part of run-tests)
#   make valgrind                 memcheck over uwmp-plan on Table I and uwmpd end to end
#   make flood-long               10 s of garbage at 10 kHz on PLAN_REQUEST (issue 9 §5)
#   make soak [SOAK_ARGS=...]     tools/soak.py: 10,000 requests against uwmpd (issue 9 §4)
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_CXX ?= clang++
FUZZ := build/fuzz
FUZZ_OBJ := $(FUZZ)/obj
FUZZ_PKGS := clang libclang-rt-14-dev
FUZZ_SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_CFLAGS := -std=c11 -O1 -g $(FUZZ_SANFLAGS) -fsanitize=fuzzer-no-link $(POSIX)
FUZZ_CXXFLAGS := -std=c++17 -O1 -g $(FUZZ_SANFLAGS) -fsanitize=fuzzer-no-link -fno-exceptions -fno-rtti
FUZZ_TARGETS := fuzz_problem fuzz_bridge fuzz_plan
FUZZ_BINS := $(addprefix $(FUZZ)/,$(FUZZ_TARGETS))
FUZZ_LIB_C := $(CORE_C) $(IO_C) $(sort $(wildcard src/lcm/*.c))
FUZZ_LIB_OBJ := $(patsubst %.c,$(FUZZ_OBJ)/%.o,$(FUZZ_LIB_C)) $(patsubst %.cpp,$(FUZZ_OBJ)/%.o,$(CORE_CXX)) \
  $(patsubst $(LCMGEN)/c/%.c,$(FUZZ_OBJ)/lcmgen/%.o,$(LCMGEN_C))
FUZZ_INC = -Iinclude -I$(GEN) -Isrc/core -Isrc/lcm -Ifuzz $(LCM_INC) $(call pkg_cflags,ccd)
$(FUZZ_OBJ)/src/core/version.o: $(VERSION_H)

.PHONY: fuzz fuzz-build fuzz-deps fuzz-corpus fuzz-regress valgrind flood-long soak
fuzz-deps:
	$(Q)UWMP_EXTRA_PKGS="$(FUZZ_PKGS)" tools/install-deps.sh

fuzz-build: fuzz-deps
	$(Q)$(MAKE) --no-print-directory -s $(FUZZ_BINS)

$(FUZZ_OBJ)/src/linalg/%.o: src/linalg/%.cpp | check-libs
	@mkdir -p $(@D)
	$(Q)$(FUZZ_CXX) -Iinclude $(call pkg_cflags,eigen3) $(FUZZ_CXXFLAGS) -c $< -o $@
$(FUZZ_OBJ)/src/%.o: src/%.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(FUZZ_CC) $(FUZZ_INC) $(FUZZ_CFLAGS) -c $< -o $@
$(FUZZ_OBJ)/lcmgen/%.o: $(LCMGEN)/c/%.c | check-libs
	@mkdir -p $(@D)
	$(Q)$(FUZZ_CC) -I$(LCMGEN)/c $(call pkg_cflags,lcm) $(FUZZ_CFLAGS) -w -c $< -o $@
$(FUZZ_OBJ)/fuzz/%.o: fuzz/%.c fuzz/fuzz_check.h $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(FUZZ_CC) $(FUZZ_INC) $(FUZZ_CFLAGS) -Wall -Wextra -c $< -o $@
$(FUZZ)/fuzz_%: $(FUZZ_OBJ)/fuzz/fuzz_%.o $(FUZZ_LIB_OBJ)
	$(Q)$(FUZZ_CXX) -fsanitize=fuzzer,address,undefined $^ $(LCM_LDLIBS) $(LDLIBS_CORE) -o $@

# Corpora are made at run time (never committed): the problem files of
# tools/scenes, a few generated solvable scenes, and encoded messages.
fuzz-corpus: $(FUZZ_BINS)
	$(Q)rm -rf $(FUZZ)/corpus/seed && mkdir -p $(FUZZ)/corpus/seed/problem $(FUZZ)/corpus/seed/bridge \
	  $(FUZZ)/corpus/fuzz_problem $(FUZZ)/corpus/fuzz_bridge $(FUZZ)/corpus/fuzz_plan
	$(Q)cp tools/scenes/*.problem $(FUZZ)/corpus/seed/problem/
	$(Q)$(PYTHON) tools/gen_scenes.py solvable sparse --count 4 --seed 9 --out $(FUZZ)/corpus/seed/problem >/dev/null 2>&1 || \
	  echo "fuzz-corpus: tools/gen_scenes.py failed; seeding from tools/scenes only" >&2
	$(Q)for f in tests/fuzz-regressions/fuzz_problem-* tests/fuzz-regressions/fuzz_plan-*; do \
	  [ -f "$$f" ] && cp "$$f" $(FUZZ)/corpus/seed/problem/; done; true
	$(Q)FUZZ_WRITE_SEEDS=$(FUZZ)/corpus/seed/bridge $(FUZZ)/fuzz_bridge
	$(Q)for f in tests/fuzz-regressions/fuzz_bridge-*; do [ -f "$$f" ] && cp "$$f" $(FUZZ)/corpus/seed/bridge/; done; true

FUZZ_ARGS ?=
fuzz: fuzz-build
	$(Q)$(MAKE) --no-print-directory fuzz-corpus
	$(Q)fuzz/run.sh $(FUZZ) $(FUZZ_SECONDS) $(FUZZ_ARGS)

# Every saved crash input replayed through its target: the regression
# tests. Built with the ordinary toolchain (tests/fuzz_replay.c links one
# target's LLVMFuzzerTestOneInput with a main that feeds it files), so
# `make test` needs no clang.
REPLAY_BINS := $(addprefix $(BUILD)/tests/replay_,$(FUZZ_TARGETS))
$(OBJ)/fuzz/%.o: fuzz/%.c fuzz/fuzz_check.h $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/core -Isrc/lcm -Ifuzz $(LCM_INC) $(POSIX) $(CFLAGS) -Wno-missing-prototypes $(DEPFLAGS) -c $< -o $@
$(BUILD)/tests/replay_%: $(OBJ)/fuzz/%.o $(OBJ)/fuzz/replay_main.o $(LIBLCMBRIDGE) $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(LCM_LDLIBS) $(LDLIBS_CORE) -o $@
run-tests: $(REPLAY_BINS)
fuzz-regress: $(REPLAY_BINS)
	$(Q)tests/test_fuzz_regressions.sh $(BUILD)/tests

# The fault tests that need a running uwmpd (tests/test_faults_daemon.c).
$(OBJ)/tests/test_faults_daemon.o: tests/test_faults_daemon.c $(LCMGEN_STAMP) | check-libs
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS) -Isrc/core -Isrc/lcm -Itests $(LCM_INC) $(POSIX) $(call pkg_cflags,cmocka) \
	  -DUWMP_TEST_UWMPD='"$(BIN)/uwmpd"' $(CFLAGS) $(DEPFLAGS) -c $< -o $@
$(BUILD)/tests/test_faults_daemon: $(OBJ)/tests/test_faults_daemon.o $(TEST_SUPPORT_OBJ) $(LCM_HARNESS_OBJ) $(LIBLCMBRIDGE) $(LIBIO) $(LIBCORE) | $(BIN)/uwmpd
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDSAN) $^ $(call pkg_libs,cmocka) $(LCM_LDLIBS) $(LDLIBS_CORE) -o $@

flood-long: $(BUILD)/tests/test_faults_daemon
	$(Q)UWMP_FLOOD_SECONDS=10 UWMP_FLOOD_HZ=10000 tools/netns.sh $(BUILD)/tests/test_faults_daemon

# valgrind memcheck: uwmp-plan on Table I, then the daemon end to end
# (tests/test_lcm_e2e.c drives a uwmpd started under valgrind). Fails on
# any error (--error-exitcode) or definite leak.
VALGRIND := valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
  --track-origins=yes --quiet --suppressions=fuzz/valgrind.supp
valgrind: deps
	$(Q)UWMP_EXTRA_PKGS=valgrind tools/install-deps.sh
	$(Q)$(MAKE) --no-print-directory $(BIN)/uwmp-plan $(BIN)/uwmpd $(BUILD)/tests/test_faults_daemon
	$(Q)sed 's/^deadline_ms .*/deadline_ms 60000/' tools/scenes/table1.problem > build/valgrind-table1.problem
	$(Q)$(VALGRIND) $(BIN)/uwmp-plan build/valgrind-table1.problem >/dev/null
	@echo "valgrind: uwmp-plan on Table I (deadline 60 s under valgrind): clean"
	$(Q)rm -f build/valgrind-uwmpd.log
	$(Q)UWMP_DAEMON_WRAPPER="$(VALGRIND) --log-file=build/valgrind-uwmpd.log" UWMP_FLOOD_SECONDS=1 UWMP_FLOOD_HZ=200 \
	  UWMP_FLOOD_DEADLINE_MS=5000 UWMP_REPLY_TIMEOUT_MS=60000 $(BUILD)/tests/test_faults_daemon
	$(Q)if [ -s build/valgrind-uwmpd.log ]; then cat build/valgrind-uwmpd.log >&2; echo "valgrind: uwmpd: errors (build/valgrind-uwmpd.log)" >&2; exit 1; fi
	@echo "valgrind: uwmpd end to end: clean"

soak: $(BIN)/uwmpd $(BIN)/uwmp-plan $(BIN)/uwmp-arm
	$(Q)$(MAKE) --no-print-directory venv lcm-python
	$(Q)tests/test_soak.sh $(SOAK_ARGS)
# ==== end of the hardening block ====================================================

# ==== benchmark suite against peers (issue 8) ==================================
# Owned by the benchmark work; keep bench rules inside this block.
#   make bench               installs OMPL and KDL (benchmark-only peers), builds
#                            them, runs tools/bench/run.py: build/bench/results.json,
#                            results.md, scaling.png (matplotlib from build/venv)
#   make bench BENCH_QUICK=1 20 scenes a family, fewer runs (CI)
#   make bench BENCH_ARGS="--arm-seeds 1 --arm-scenes 50"   more run.py options
# The whole-arm peers (uwmp-ompl-arm: OMPL RRTConnect in joint space, and
# tool-down constrained planning, FCL collision) need libfcl-dev too.
# OMPL's pkg-config asks for -std=c++14 (dropped: the peer is C++17); the peer
# links uwmp's own parser and workspace for the same cube world.
.PHONY: bench bench-peers
BENCH_QUICK ?= 0
BENCH_ARGS ?=
bench:
	$(Q)UWMP_EXTRA_PKGS="libompl-dev libfcl-dev liborocos-kdl-dev" tools/install-deps.sh
	$(Q)$(MAKE) --no-print-directory bench-peers venv
	$(Q)$(VENV)/bin/python tools/bench/run.py $(if $(filter 1,$(BENCH_QUICK)),--quick) $(BENCH_ARGS)

bench-peers: $(BIN)/uwmp-bench $(BIN)/uwmp-plan $(BIN)/uwmpd $(BIN)/uwmp-kdl-ik $(BIN)/uwmp-ompl-tip \
             $(BIN)/uwmp-ompl-arm

$(BIN)/uwmp-ompl-tip: tools/peers/ompl_tip.cpp $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) -std=c++17 -O2 -Wall $(CPPFLAGS) $(filter-out -std=%,$(call pkg_cflags,ompl)) $< $(LIBIO) $(LIBCORE) \
	  -lompl $(LDLIBS_CORE) -o $@

$(BIN)/uwmp-ompl-arm: tools/peers/ompl_arm.cpp tools/peers/arm_world.h $(LIBIO) $(LIBCORE)
	@mkdir -p $(@D)
	$(Q)$(CXX) -std=c++17 -O2 -Wall -Wno-maybe-uninitialized $(CPPFLAGS) $(filter-out -std=%,$(call pkg_cflags,ompl fcl)) $< $(LIBIO) $(LIBCORE) \
	  -lompl $(call pkg_libs,fcl) $(LDLIBS_CORE) -o $@
# ==== end of the benchmark block ===================================================

# ==== mutation testing (issue 17 part 5) ========================================
# Owned by the mutation work; keep its rules inside this block.
#   make mutation                     every mutant of src/core, src/lcm, src/io (days: sample instead)
#   make mutation MUTATION_SAMPLE=N   a fixed seeded sample of N compilable mutants (CI: 20)
#   MUTATION_FILES="src/core/collide.c ..."   only these files
#   MUTATION_JOBS=N (default: cores)  MUTATION_SEED=S (default 1)  MUTATION_REV=HEAD (a commit,
#                                     not the work tree's tracked files)  MUTATION_TIMEOUT_FACTOR=3
# universalmutator (pinned in tools/requirements.txt) makes the mutants; tools/mutation/run.py
# builds each in a plain copy under build/mutation/work-N and runs the cmocka test programs.
# Report: build/mutation/report.md, report.json. Equivalent mutants: tools/mutation/equivalent.txt.
# See docs/testing.md, "Mutation testing".
MUTATION_SAMPLE ?= 0
MUTATION_FILES ?=
MUTATION_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
MUTATION_SEED ?= 1
MUTATION_REV ?=
MUTATION_TIMEOUT_FACTOR ?= 3
.PHONY: mutation
mutation: deps
	$(Q)$(MAKE) --no-print-directory venv
	$(Q)MUTATION_FILES="$(MUTATION_FILES)" MUTATION_REV="$(MUTATION_REV)" $(VENV)/bin/python tools/mutation/run.py \
	  --sample $(MUTATION_SAMPLE) --seed $(MUTATION_SEED) --jobs $(MUTATION_JOBS) --timeout-factor $(MUTATION_TIMEOUT_FACTOR)
# ==== end of the mutation block =================================================

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)

# ==== packaging: install, pkg-config, man pages, systemd, deb (issue 15) ============
# Owned by the packaging work; keep its rules inside this block.
#   make install [PREFIX=/usr/local] [DESTDIR=]   programs, static libraries, headers, uwmp.pc,
#                 man pages, docs, LCM types, peers (libexec/uwmp/), uwmpd.service
#   make stage    the same into $(STAGE) with PREFIX=/usr (tests/test_install.sh, make deb)
#   make deb      build/deb/uwmp_$(VERSION)_ARCH.deb from that staged tree (dpkg-deb)
DOCDIR = $(PREFIX)/share/doc/uwmp
MANDIR = $(PREFIX)/share/man/man1
LIBEXECDIR = $(PREFIX)/libexec/uwmp
UNITDIR = $(PREFIX)/lib/systemd/system
MAN := $(BUILD)/man
MAN_PAGES := $(addprefix $(MAN)/,$(addsuffix .1,$(PROGRAMS)))
PEER_NAMES := uwmp-kdl-ik uwmp-ompl-tip uwmp-ompl-arm
INSTALL_DOCS := README.md $(sort $(wildcard docs/*.md))
STAGE := $(BUILD)/stage
.PHONY: man stage deb test-builds

man: $(MAN_PAGES)
# help2man (Debian) from each program's --help and --version.
$(MAN)/%.1: $(BIN)/% VERSION
	@mkdir -p $(@D)
	$(Q)help2man --no-info --no-discard-stderr --name="$(man_name_$*)" --output=$@ $< || \
	  { echo "man: help2man failed for $< (tools/install-deps.sh installs it)" >&2; exit 1; }
man_name_uwmpd := the uwmp motion planner daemon, over LCM
man_name_uwmp-plan := plan an underwater manipulator's motion from a problem file
man_name_uwmp-arm := the arm model: URDF, forward and inverse kinematics
man_name_uwmp-bench := benchmarks of the uwmp planner against its peers

# Substitute @PREFIX@ @DOCDIR@ @VERSION@ into a packaging/*.in file.
subst = sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@DOCDIR@|$(DOCDIR)|g' -e 's|@VERSION@|$(VERSION)|g'

install: $(PROGRAM_BINS) $(LIBCORE) $(LIBIO) $(LIBLCMBRIDGE) $(MAN_PAGES)
	$(Q)install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/include/uwmp/lcm \
	  $(DESTDIR)$(PREFIX)/share/uwmp/lcm_types $(DESTDIR)$(DOCDIR) $(DESTDIR)$(MANDIR) $(DESTDIR)$(LIBEXECDIR) \
	  $(DESTDIR)$(UNITDIR)
	$(Q)install -m 755 $(PROGRAM_BINS) $(DESTDIR)$(PREFIX)/bin/
	$(Q)install -m 644 $(LIBCORE) $(LIBIO) $(LIBLCMBRIDGE) $(DESTDIR)$(PREFIX)/lib/
	$(Q)install -m 644 include/uwmp/*.h $(DESTDIR)$(PREFIX)/include/uwmp/
	$(Q)install -m 644 src/lcm/bridge.h $(LCMGEN_H) $(DESTDIR)$(PREFIX)/include/uwmp/lcm/
	$(Q)install -m 644 $(LCM_DEFS) $(DESTDIR)$(PREFIX)/share/uwmp/lcm_types/
	$(Q)install -m 644 $(INSTALL_DOCS) $(DESTDIR)$(DOCDIR)/
	$(Q)install -m 644 $(MAN_PAGES) $(DESTDIR)$(MANDIR)/
	$(Q)for p in $(PEER_NAMES); do if [ -x $(BIN)/$$p ]; then install -m 755 $(BIN)/$$p $(DESTDIR)$(LIBEXECDIR)/; fi; done
	$(Q)$(subst) packaging/uwmp.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/uwmp.pc
	$(Q)$(subst) packaging/uwmpd.service.in > $(DESTDIR)$(UNITDIR)/uwmpd.service
	@echo "install: uwmp $(VERSION) under $(DESTDIR)$(PREFIX)"

# tests/test_builds.sh: gcc -O0/-O2/-march=native and clang -O2/-march=native
# builds under build/xb/, Table I's bytes compared across them (.ci/run).
test-builds:
	$(Q)tests/test_builds.sh

stage:
	$(Q)rm -rf $(STAGE)
	$(Q)$(MAKE) --no-print-directory install PREFIX=/usr DESTDIR=$(abspath $(STAGE)) >/dev/null

deb: stage
	$(Q)tools/make-deb.sh $(STAGE) build/deb $(VERSION)
# ==== end of the packaging block ====================================================

# ==== lint and format (issue 15) ======================================================
#   make lint           clang-tidy (.clang-tidy) and cppcheck (tools/cppcheck.supp) over src/:
#                       every finding is an error; tools from Debian (make lint-deps)
#   make format         clang-format -i (.clang-format) over the C/C++ sources
#   make format-check   fail, listing the files, where clang-format would change a line
LINT_PKGS := clang-tidy cppcheck clang-format
LINT_C := $(sort $(wildcard src/*/*.c))
LINT_CXX := $(sort $(wildcard src/*/*.cpp))
LINT_INC = -Iinclude -I$(GEN) -Isrc/core -Isrc/lcm -Isrc/cli -isystem $(LCMGEN)/c \
  $(call pkg_cflags,ccd lcm eigen3) $(POSIX)
FORMAT_FILES := $(sort $(wildcard src/*/*.c src/*/*.h src/*/*.cpp include/uwmp/*.h tests/*.c tests/*/*.c \
  tests/*/*.h fuzz/*.c fuzz/*.h tools/peers/*.cpp tools/peers/*.h))
.PHONY: lint lint-deps format format-check
lint-deps:
	$(Q)UWMP_EXTRA_PKGS="$(LINT_PKGS)" tools/install-deps.sh

lint: lint-deps
	$(Q)$(MAKE) --no-print-directory -s $(VERSION_H) $(LCMGEN_STAMP) >/dev/null
	$(Q)fail=0; for f in $(LINT_C); do clang-tidy --quiet $$f -- -std=c11 $(LINT_INC) 2>/dev/null || fail=1; done; \
	for f in $(LINT_CXX); do clang-tidy --quiet $$f -- -std=c++17 -fno-exceptions $(LINT_INC) 2>/dev/null || fail=1; done; \
	if [ $$fail -ne 0 ]; then echo "lint: clang-tidy found the problems above (.clang-tidy)" >&2; exit 1; fi
	$(Q)cppcheck --quiet --std=c11 --enable=warning,performance,portability --inline-suppr --error-exitcode=1 \
	  --suppressions-list=tools/cppcheck.supp --template='{file}:{line}: {severity}: {message} [{id}]' \
	  -Iinclude -I$(GEN) -Isrc/core -Isrc/lcm -Isrc/cli -I$(LCMGEN)/c -D_POSIX_C_SOURCE=200809L -D__GNUC__ src || \
	  { echo "lint: cppcheck found the problems above (tools/cppcheck.supp)" >&2; exit 1; }
	@echo "lint: clang-tidy and cppcheck: $(words $(LINT_C) $(LINT_CXX)) files of src/ clean"

format: lint-deps
	$(Q)clang-format -i $(FORMAT_FILES)

format-check: lint-deps
	$(Q)bad=$$(for f in $(FORMAT_FILES); do clang-format --dry-run -Werror $$f >/dev/null 2>&1 || echo $$f; done); \
	if [ -n "$$bad" ]; then echo "format-check: clang-format (.clang-format) would change:" $$bad \
	  "— run make format" >&2; exit 1; fi; echo "format-check: $(words $(FORMAT_FILES)) files follow .clang-format"
# ==== end of the lint block ============================================================
