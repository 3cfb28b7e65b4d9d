# SPDX-License-Identifier: GPL-3.0-or-later
# metamorph - build, test, run, bench, deps.
#
#   make run     install missing Debian packages, build, run the demo job
#   make test    install, build with -Werror, run every test, then again
#                under ASan+UBSan
#   make deps    only the package step (idempotent: dpkg-query first)
#   make         build build/metamorph (never calls apt: on a cluster,
#                with the site's modules; docs/slurm.md "Building on a cluster")
#   make install PREFIX=DIR   bin/metamorph, share/metamorph/{slurm,tools,configs}
#   make uninstall PREFIX=DIR
#   make NO_RENDER=1          without cairo: `metamorph render` says so
#   make show-deps            how each dependency was found
#
# Sources are found by wildcard: a new module's .c under common/, worker/,
# master/, render/, app/ or bench/ is built and linked without editing this file;
# tests/test_<module>.c becomes build/tests/test_<module>.

SHELL := /bin/bash
BUILD ?= build
# Quiet rules ("  CC file"); `make V=1` prints the full commands.
ifeq ($(V),1)
Q :=
else
Q := @
endif

# Debian packages the project needs to build, test and run.
DEB_PACKAGES := gcc g++ make pkg-config openmpi-bin libopenmpi-dev libcgal-dev \
  libgmp-dev libmpfr-dev libhdf5-dev hdf5-tools libcmocka-dev libinih-dev \
  libcairo2-dev ffmpeg python3-h5py python3-numpy python3-matplotlib \
  slurm-wlm slurmctld slurmd slurm-client libpmix-dev

# mpicc is the C compiler unless the user chose one (CC ?= would not work:
# make defines CC itself).
ifeq ($(origin CC),default)
CC := mpicc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

# ---- dependencies ----------------------------------------------------------
# Found the way clusters provide them, by tools/find-deps.sh (the order it
# tries is in its header and in docs/slurm.md): HDF5, CGAL + Boost, GMP,
# libinih, cairo (optional: without it, or with NO_RENDER=1, there is no
# render layer and app/cmd_render_none.c stands in for the subcommand).
# The result is cached in $(BUILD)/deps.mk until a setting changes. Goals
# that compile nothing never look.
PKG_CONFIG ?= pkg-config
NO_DEPS_GOALS := deps clean check-layers uninstall test run test-slurm
DEPS_MK := $(BUILD)/deps.mk
ifneq ($(filter-out $(NO_DEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
DEPS_RC := $(shell mkdir -p '$(BUILD)' && CC='$(CC)' CXX='$(CXX)' PKG_CONFIG='$(PKG_CONFIG)' \
  NO_RENDER='$(NO_RENDER)' HDF5_DIR='$(HDF5_DIR)' CGAL_DIR='$(CGAL_DIR)' BOOST_DIR='$(BOOST_DIR)' \
  GMP_DIR='$(GMP_DIR)' INIH_DIR='$(INIH_DIR)' bash tools/find-deps.sh --cache '$(DEPS_MK)'; echo $$?)
ifneq ($(DEPS_RC),0)
$(error tools/find-deps.sh failed (exit $(DEPS_RC)))
endif
include $(DEPS_MK)
# One line per missing dependency on stderr, saying what was tried and
# what to set; the last one stops make.
ifneq ($(DEPS_MISSING),)
$(foreach d,$(filter-out $(lastword $(DEPS_MISSING)),$(DEPS_MISSING)),$(file >>/dev/stderr,$(DEPS_MISSING_$(d))))
$(error $(DEPS_MISSING_$(lastword $(DEPS_MISSING))))
endif
endif
CMOCKA_LIBS = $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null || echo -lcmocka)

VERSION := 0.1.0
GIT_REV := $(shell git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)

OPT ?= -O2
WARN := -Wall -Wextra
ifeq ($(WERROR),1)
WARN += -Werror
endif
ifeq ($(SAN),1)
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
endif

CPPFLAGS := -I. -D_POSIX_C_SOURCE=200809L
CFLAGS := -std=c11 $(OPT) -g $(WARN) -ffp-contract=off $(SANFLAGS) $(HDF5_CFLAGS) $(INIH_CFLAGS) $(CAIRO_CFLAGS)
CXXFLAGS := -std=c++17 $(OPT) -g $(WARN) -ffp-contract=off -frounding-math $(SANFLAGS) \
  $(HDF5_CFLAGS) $(CGAL_CFLAGS) $(BOOST_CFLAGS) $(GMP_CFLAGS)
CORE_LDLIBS = $(HDF5_LIBS) $(INIH_LIBS) $(GMP_LIBS) -lstdc++ -lm

# The layers, one static library each (build/lib/libmm_LAYER.a), and the
# layers each one uses (closed: the whole list). tools/check-layers.sh
# enforces the same arrows on the includes (`make check-layers`):
#   core    common, worker, master (master and worker never use each other)
#   render  the pictures library (cairo)
#   app     config loading and the subcommands (app/main.c is the binary's)
#   bench   the benchmarks: the core and app/app.h's config loading
# Without cairo (RENDER=0) the render layer is left out and app/ builds
# app/cmd_render_none.c instead of app/cmd_render.c.
LAYERS := common worker master $(if $(filter 1,$(RENDER)),render) app bench
USES_common :=
USES_worker := common
USES_master := common
USES_render := worker common
USES_app := $(filter $(LAYERS),render) master worker common
USES_bench := app master worker common
# The order the linker reads them in: each before the layers it uses.
LINK_ORDER := bench app render master worker common

SRC_common := $(sort $(wildcard common/*.c common/*.cpp))
SRC_worker := $(sort $(wildcard worker/*.c worker/*/*.c worker/*.cpp worker/*/*.cpp))
SRC_master := $(sort $(wildcard master/*.c master/*/*.c))
SRC_render := $(sort $(wildcard render/*.c))
SRC_app := $(sort $(filter-out app/main.c $(if $(filter render,$(LAYERS)),app/cmd_render_none.c,app/cmd_render.c),$(wildcard app/*.c)))
SRC_bench := $(sort $(wildcard bench/*.c))
objs = $(patsubst %.c,$(BUILD)/obj/%.o,$(patsubst %.cpp,$(BUILD)/obj/%.o,$(1)))
lib = $(BUILD)/lib/libmm_$(1).a
MAIN_OBJ := $(BUILD)/obj/app/main.o
TEST_SRC_ALL := $(sort $(wildcard tests/test_*.c))

# The libraries LAYERS need, in link order; the system libraries they need.
layer_closure = $(sort $(1) $(foreach l,$(1),$(USES_$(l))))
layer_libs = $(foreach l,$(LINK_ORDER),$(if $(filter $(l),$(call layer_closure,$(1))),$(call lib,$(l))))
layer_ldlibs = $(if $(filter render,$(call layer_closure,$(1))),$(CAIRO_LIBS)) $(CORE_LDLIBS)
# A test links the layers its own #include lines name (tests/test_sim.c
# includes worker/ and common/ headers: libmm_worker.a libmm_common.a), so
# a core test cannot reach render or app.
LAYER_NAMES := common worker master render app bench
test_layers = $(filter $(LAYER_NAMES),$(shell sed -n 's|^[[:space:]]*\#[[:space:]]*include[[:space:]]*"\([a-z_]*\)/.*|\1|p' $(1)))
# A test of a layer this build leaves out (render, without cairo) is not built.
$(foreach t,$(TEST_SRC_ALL:tests/%.c=%),$(eval $(t)_LAYERS := $(call test_layers,tests/$(t).c)))
TEST_SRC := $(foreach t,$(TEST_SRC_ALL:tests/%.c=%),$(if $(filter-out $(LAYERS),$($(t)_LAYERS)),,tests/$(t).c))
TEST_BIN := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC))

# Rebuild everything when the flags change (e.g. -Werror or sanitizers).
FLAGS_STAMP := $(BUILD)/flags.stamp
FLAGS_NOW := $(CC) $(CXX) $(CPPFLAGS) $(CFLAGS) $(CXXFLAGS)

.PHONY: all deps build run test test-unit test-slurm bench clean check-layers config-reference \
  tests-bin show-deps install uninstall

all: build

build: $(BUILD)/metamorph

$(FLAGS_STAMP): FORCE
	@mkdir -p $(BUILD)
	@if [ "$$(cat $@ 2>/dev/null)" != '$(FLAGS_NOW)' ]; then echo '$(FLAGS_NOW)' > $@; fi

FORCE:

# Only common/version.o carries the version and git revision, so a commit
# rebuilds one file, not the tree.
GITREV_STAMP := $(BUILD)/gitrev.stamp
$(GITREV_STAMP): FORCE
	@mkdir -p $(BUILD)
	@if [ "$$(cat $@ 2>/dev/null)" != '$(VERSION) $(GIT_REV)' ]; then echo '$(VERSION) $(GIT_REV)' > $@; fi

$(BUILD)/obj/common/version.o: common/version.c $(FLAGS_STAMP) $(GITREV_STAMP)
	@mkdir -p $(dir $@)
	@echo "  CC      $<"
	$(Q)$(CC) $(CPPFLAGS) -DMM_VERSION='"$(VERSION)"' -DMM_GIT_REV='"$(GIT_REV)"' $(CFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.c $(FLAGS_STAMP)
	@mkdir -p $(dir $@)
	@echo "  CC      $<"
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/%.o: %.cpp $(FLAGS_STAMP)
	@mkdir -p $(dir $@)
	@echo "  CXX     $<"
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) -MMD -MP -c $< -o $@

define LAYER_RULE
$(call lib,$(1)): $(call objs,$(SRC_$(1)))
	@mkdir -p $$(dir $$@)
	@echo "  AR      $$@"
	$(Q)rm -f $$@ && ar rcs $$@ $$^
endef
$(foreach l,$(LAYERS),$(eval $(call LAYER_RULE,$(l))))

ALL_LIBS := $(call layer_libs,$(LAYERS))
$(BUILD)/metamorph: $(MAIN_OBJ) $(ALL_LIBS)
	@echo "  LINK    $@"
	$(Q)$(CC) $(CFLAGS) -o $@ $(MAIN_OBJ) $(ALL_LIBS) $(call layer_ldlibs,$(LAYERS))

define TEST_RULE
$(BUILD)/tests/$(1): tests/$(1).c $$(call layer_libs,$$($(1)_LAYERS)) $(FLAGS_STAMP)
	@mkdir -p $$(dir $$@)
	@echo "  LINK    $$@"
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -o $$@ $$< $$(call layer_libs,$$($(1)_LAYERS)) $(CMOCKA_LIBS) \
	  $$(call layer_ldlibs,$$($(1)_LAYERS))
endef
$(foreach t,$(TEST_SRC:tests/%.c=%),$(eval $(call TEST_RULE,$(t))))

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)

# ---- packages -------------------------------------------------------------
deps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "deps: installing$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then echo "deps: missing packages and not root; run: sudo apt-get install$$missing" >&2; exit 1; fi; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	else echo "deps: all Debian packages present"; fi

# ---- the two commands -----------------------------------------------------
RUN_OUT ?= runs/demo
run: deps
	$(MAKE) build
	bash tools/run-demo.sh $(BUILD)/metamorph $(RUN_OUT)

test: deps check-layers
	$(MAKE) WERROR=1 BUILD=build build tests-bin
	bash tests/run.sh build
	$(MAKE) WERROR=1 SAN=1 OPT=-O1 BUILD=build-asan build tests-bin
	MM_SANITIZED=1 bash tests/run.sh build-asan

tests-bin: $(TEST_BIN)

test-unit: check-layers build tests-bin
	bash tests/run.sh $(BUILD)

# One line per #include that crosses a forbidden line between layers.
check-layers:
	@bash tools/check-layers.sh

test-slurm: deps
	$(MAKE) build
	bash tests/it_slurm.sh $(BUILD)

bench: build
	$(BUILD)/metamorph bench physics --csv $(BUILD)/bench-physics.csv

# How each dependency was found (tools/find-deps.sh; docs/slurm.md "Building on a cluster").
show-deps:
	$(info MPI      $(MPI_FROM), CC=$(CC))
	$(info HDF5     $(HDF5_FROM): $(strip $(HDF5_CFLAGS) $(HDF5_LIBS)))
	$(info CGAL     $(CGAL_FROM) $(CGAL_CFLAGS))
	$(info Boost    $(BOOST_FROM) $(BOOST_CFLAGS))
	$(info GMP      $(GMP_FROM): $(strip $(GMP_CFLAGS) $(GMP_LIBS)))
	$(info libinih  $(INIH_FROM): $(strip $(INIH_CFLAGS) $(INIH_LIBS)))
	$(info cairo    $(CAIRO_FROM)$(if $(CAIRO_LIBS),: $(CAIRO_LIBS)))
	$(info render   $(if $(filter 1,$(RENDER)),yes,no: `metamorph render` says this build has no pictures))
	@:

# ---- install ----------------------------------------------------------------
# PREFIX/bin/metamorph and PREFIX/share/metamorph/{slurm,tools,configs}:
# the Slurm scripts there find the binary in PREFIX/bin and their
# siblings (configs/, tools/figures.py) beside them. DESTDIR stages.
PREFIX ?= /usr/local
SHARE_DIR = $(DESTDIR)$(PREFIX)/share/metamorph
# Scripts (755): every slurm/ file and the tools a user runs (not the
# developer's check-layers, config-reference, compare-outputs); configs (644).
INSTALL_SCRIPTS := $(sort $(wildcard slurm/*)) \
  tools/figures.py tools/cross_score.py tools/mm_schema.py tools/mpi-env.sh tools/mpirun tools/run-demo.sh tools/plot_workprecision.py
INSTALL_CONFIGS := $(sort $(wildcard configs/*.ini))
INSTALL_SHARE := $(INSTALL_SCRIPTS) $(INSTALL_CONFIGS)
install: build
	@echo "  INSTALL $(DESTDIR)$(PREFIX)/bin/metamorph, $(SHARE_DIR)/"
	$(Q)install -d '$(DESTDIR)$(PREFIX)/bin' $(addprefix '$(SHARE_DIR)'/,slurm tools configs)
	$(Q)install -m 755 $(BUILD)/metamorph '$(DESTDIR)$(PREFIX)/bin/metamorph'
	$(Q)for f in $(INSTALL_SCRIPTS); do install -m 755 $$f '$(SHARE_DIR)'/$$f || exit 1; done
	$(Q)install -m 644 $(INSTALL_CONFIGS) '$(SHARE_DIR)'/configs/

# Removes what install put there (and the folders it made, when empty).
uninstall:
	@echo "  UNINSTALL $(DESTDIR)$(PREFIX)/bin/metamorph, $(SHARE_DIR)/"
	$(Q)rm -f '$(DESTDIR)$(PREFIX)/bin/metamorph' $(addprefix '$(SHARE_DIR)'/,$(INSTALL_SHARE))
	$(Q)for d in slurm tools configs ''; do \
	  [ ! -d '$(SHARE_DIR)'/$$d ] || rmdir --ignore-fail-on-non-empty '$(SHARE_DIR)'/$$d; done

config-reference: build
	bash tools/config-reference.sh $(BUILD)/metamorph docs/config.md

clean:
	rm -rf build build-asan
