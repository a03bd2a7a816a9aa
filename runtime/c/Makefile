# Robot runtime: static libraries and the demo from generated/<world>/ + runtime/c/.
#
#   make -f runtime/c/Makefile WORLD=myworld GEN=gen_my      # from anywhere (see Paths)
#   make -C runtime/c                    # WORLD=paper, GEN=generated/paper, CC=cc
#   make -C runtime/c lib-float CC=arm-none-eabi-gcc ARCH='-mcpu=cortex-m4 -mthumb ...'
#   make -C runtime/c SAN=1 run          # with -fsanitize=address,undefined (tests)
#   make -s -C runtime/c where           # print the build directory of these settings
#
# Targets: all (default: both libraries and both demos), lib (both libraries only),
# lib-double, lib-float (bare metal: the library needs <math.h> only, no stdio),
# run (both demos, labelled), where, clean (this build directory only).
#
# Paths: GEN and OUT may be relative to the directory make runs in, which is this
# directory under `make -C runtime/c` and your own directory under
# `make -f runtime/c/Makefile`; they are made absolute before use (printed by `where`).
#
# Builds cannot go stale: everything goes to $(OUT)/<world>/<compiler tag>/, where the
# tag names the compiler, its target and version (e.g. gcc-x86_64-linux-gnu-12); every
# object depends on the generated files, the runtime headers and a stamp file holding the
# compiler's identity, the flags and the absolute GEN, rewritten only when they change.
#   $(BUILD)/libnf_<world>.a, libnf_<world>_float.a, demo_<world>, demo_<world>_float

HERE := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))

WORLD ?= paper
GEN ?= $(HERE)/../../generated/$(WORLD)
OUT ?= $(HERE)/build
CC ?= cc
# Optimisation and extra flags (user-settable); ARCH: target flags (-mcpu=..., -mfpu=...).
CFLAGS ?= -O2
ARCH ?=
RUN_ARGS ?=

GEN_ABS := $(abspath $(GEN))
OUT_ABS := $(abspath $(OUT))

# The archiver that belongs to the compiler (a cross gcc knows its own), unless given.
ifeq ($(origin AR),default)
AR := $(shell $(CC) -print-prog-name=ar 2>/dev/null)
ifeq ($(AR),)
AR := ar
endif
endif

CC_MACHINE := $(shell $(CC) -dumpmachine 2>/dev/null)
CC_VERSION := $(shell $(CC) -dumpversion 2>/dev/null)
CC_IDENT := $(shell $(CC) --version 2>/dev/null | head -n 1)
ifeq ($(CC_VERSION),)
$(error CC=$(CC) does not run (no -dumpversion); give a C compiler, e.g. CC=gcc)
endif
ifneq ($(words $(CC)),1)
CC_NAME := $(subst $() ,_,$(notdir $(CC)))
else
CC_NAME := $(notdir $(CC))
endif
CC_TAG := $(CC_NAME)-$(CC_MACHINE)-$(CC_VERSION)$(if $(filter 1,$(SAN)),-san)$(if $(strip $(ARCH)),-arch)
BUILD := $(OUT_ABS)/$(WORLD)/$(CC_TAG)

ifeq ($(wildcard $(GEN_ABS)/nf_$(WORLD).h),)
ifneq ($(MAKECMDGOALS),clean)
ifneq ($(MAKECMDGOALS),where)
$(error GEN=$(GEN) resolves to $(GEN_ABS), which has no nf_$(WORLD).h: run \
  `nfgen generate WORLD.toml --out DIR` and give GEN=DIR (relative to $(CURDIR), where \
  make runs; under make -C that is runtime/c, so prefer -f runtime/c/Makefile or an \
  absolute path) and WORLD=<the world's name>)
endif
endif
endif

WARN = -std=c99 -pedantic -Wall -Wextra -Werror -Wshadow
FLOATWARN = -Wdouble-promotion -Wfloat-conversion
ifeq ($(SAN),1)
SANFLAGS = -g -fsanitize=address,undefined -fno-sanitize-recover=all
endif
DEPFLAGS = -MMD -MP
BASEFLAGS = $(WARN) $(CFLAGS) $(ARCH) $(SANFLAGS) $(DEPFLAGS) -I$(GEN_ABS) -I$(HERE)
CFLAGS_D = $(BASEFLAGS) -DNF_WORLD_HEADER='"nf_$(WORLD).h"'
CFLAGS_F = $(BASEFLAGS) $(FLOATWARN) -DNF_WORLD_HEADER='"nf_$(WORLD)_float.h"'
LDFLAGS_ALL = $(ARCH) $(SANFLAGS) $(LDFLAGS)

# Stamp: rewritten (and so newer than every object) only when its text changes.
STAMP := $(BUILD)/flags.stamp
STAMP_TEXT := cc=$(CC) [$(CC_IDENT)] ar=$(AR) gen=$(GEN_ABS) d=$(CFLAGS_D) f=$(CFLAGS_F) ld=$(LDFLAGS_ALL)
ifneq ($(MAKECMDGOALS),clean)
ifneq ($(MAKECMDGOALS),where)
ifneq ($(file <$(STAMP)),$(STAMP_TEXT))
$(shell mkdir -p '$(BUILD)/double' '$(BUILD)/float')
$(file >$(STAMP),$(STAMP_TEXT))
endif
endif
endif

LIB_D = $(BUILD)/libnf_$(WORLD).a
LIB_F = $(BUILD)/libnf_$(WORLD)_float.a
DEMO_D = $(BUILD)/demo_$(WORLD)
DEMO_F = $(BUILD)/demo_$(WORLD)_float
HDRS = $(HERE)/nf_controller.h $(HERE)/nf_strict_fp.h $(STAMP)

all: $(LIB_D) $(LIB_F) $(DEMO_D) $(DEMO_F)
lib: $(LIB_D) $(LIB_F)
lib-double: $(LIB_D)
lib-float: $(LIB_F)

$(BUILD)/double/nf_$(WORLD).o: $(GEN_ABS)/nf_$(WORLD).c $(GEN_ABS)/nf_$(WORLD).h $(HDRS)
	$(CC) $(CFLAGS_D) -c $< -o $@

$(BUILD)/float/nf_$(WORLD)_float.o: $(GEN_ABS)/nf_$(WORLD)_float.c $(GEN_ABS)/nf_$(WORLD)_float.h $(HDRS)
	$(CC) $(CFLAGS_F) -c $< -o $@

$(BUILD)/double/%.o: $(HERE)/%.c $(GEN_ABS)/nf_$(WORLD).h $(HDRS)
	$(CC) $(CFLAGS_D) -c $< -o $@

$(BUILD)/float/%.o: $(HERE)/%.c $(GEN_ABS)/nf_$(WORLD)_float.h $(HDRS)
	$(CC) $(CFLAGS_F) -c $< -o $@

$(LIB_D): $(BUILD)/double/nf_$(WORLD).o $(BUILD)/double/nf_controller.o
	rm -f $@ && $(AR) rcs $@ $^

$(LIB_F): $(BUILD)/float/nf_$(WORLD)_float.o $(BUILD)/float/nf_controller.o
	rm -f $@ && $(AR) rcs $@ $^

$(DEMO_D): $(BUILD)/double/demo.o $(LIB_D)
	$(CC) $(LDFLAGS_ALL) -o $@ $^ -lm

$(DEMO_F): $(BUILD)/float/demo.o $(LIB_F)
	$(CC) $(LDFLAGS_ALL) -o $@ $^ -lm

run: $(DEMO_D) $(DEMO_F)
	@echo "== double precision: $(DEMO_D) $(RUN_ARGS)"
	@$(DEMO_D) $(RUN_ARGS)
	@echo "== float precision: $(DEMO_F) $(RUN_ARGS)"
	@$(DEMO_F) $(RUN_ARGS)

where:
	@echo $(BUILD)

clean:
	rm -rf '$(BUILD)'

.PHONY: all lib lib-double lib-float run where clean

-include $(wildcard $(BUILD)/double/*.d $(BUILD)/float/*.d)
