# Robot runtime: static library and demo from generated/<world>/ + runtime/c/, both precisions.
#
#   make -C runtime/c                    # WORLD=paper, GEN=../../generated/paper, CC=cc
#   make -C runtime/c CC=arm-linux-gnueabihf-gcc     # cross-compile
#   make -C runtime/c WORLD=myworld GEN=/path/to/generated/myworld
#   make -C runtime/c SAN=1              # with -fsanitize=address,undefined (tests)
#
# Outputs in build/: libnf_$(WORLD).a, libnf_$(WORLD)_float.a, demo_$(WORLD), demo_$(WORLD)_float.

WORLD ?= paper
GEN ?= ../../generated/$(WORLD)
CC ?= cc
AR ?= ar
OUT ?= build
OPT ?= -O2
WARN = -std=c99 -pedantic -Wall -Wextra -Werror -Wshadow
FLOATWARN = -Wdouble-promotion -Wfloat-conversion
ifeq ($(SAN),1)
OPT += -g -fsanitize=address,undefined -fno-sanitize-recover=all
LDSAN = -fsanitize=address,undefined
endif
CFLAGS_D = $(WARN) $(OPT) -I$(GEN) -I. -DNF_WORLD_HEADER='"nf_$(WORLD).h"'
CFLAGS_F = $(WARN) $(FLOATWARN) $(OPT) -I$(GEN) -I. -DNF_WORLD_HEADER='"nf_$(WORLD)_float.h"'

LIB_D = $(OUT)/libnf_$(WORLD).a
LIB_F = $(OUT)/libnf_$(WORLD)_float.a

all: $(LIB_D) $(LIB_F) $(OUT)/demo_$(WORLD) $(OUT)/demo_$(WORLD)_float

$(OUT):
	mkdir -p $(OUT)

$(OUT)/%_d.o: %.c nf_controller.h nf_sim.h $(GEN)/nf_$(WORLD).h | $(OUT)
	$(CC) $(CFLAGS_D) -c $< -o $@

$(OUT)/%_f.o: %.c nf_controller.h nf_sim.h $(GEN)/nf_$(WORLD)_float.h | $(OUT)
	$(CC) $(CFLAGS_F) -c $< -o $@

$(OUT)/gen_d.o: $(GEN)/nf_$(WORLD).c $(GEN)/nf_$(WORLD).h | $(OUT)
	$(CC) $(CFLAGS_D) -c $< -o $@

$(OUT)/gen_f.o: $(GEN)/nf_$(WORLD)_float.c $(GEN)/nf_$(WORLD)_float.h | $(OUT)
	$(CC) $(CFLAGS_F) -c $< -o $@

$(LIB_D): $(OUT)/gen_d.o $(OUT)/nf_controller_d.o
	$(AR) rcs $@ $^

$(LIB_F): $(OUT)/gen_f.o $(OUT)/nf_controller_f.o
	$(AR) rcs $@ $^

$(OUT)/demo_$(WORLD): $(OUT)/demo_d.o $(LIB_D)
	$(CC) $(LDSAN) -o $@ $^ -lm

$(OUT)/demo_$(WORLD)_float: $(OUT)/demo_f.o $(LIB_F)
	$(CC) $(LDSAN) -o $@ $^ -lm

run: all
	$(OUT)/demo_$(WORLD) && $(OUT)/demo_$(WORLD)_float

clean:
	rm -rf $(OUT)

.PHONY: all run clean
