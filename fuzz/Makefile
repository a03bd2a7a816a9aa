# Fuzz targets for the generated evaluation and the robot controller, both precisions.
#
#   make -C fuzz [OUT=dir]           # libFuzzer targets (clang-14): $(OUT)/fuzz_<target>
#   make -C fuzz san [OUT=dir]       # the targets with a plain main (standalone.c), gcc
#                                    # -fsanitize=address,undefined: $(OUT)/san_<target>
#   make -C fuzz edge [OUT=dir]      # edge_cases.c, sanitized: $(OUT)/edge_{double,float}
#
# Targets: eval_double, eval_float, controller_double, controller_float. Driver and
# bounded runs: fuzz/run.py. Inputs: corpus/<target>/ (seeds), regressions/<target>/,
# regressions/known/<target>/ (findings in the generated code: they fail when run with
# NF_FUZZ_STRICT=2 in the environment).
# The generated code and the controller are compiled once per precision and flavour.

WORLD ?= paper
GEN ?= ../generated/$(WORLD)
RT ?= ../runtime/c
OUT ?= build
CLANG ?= clang-14
# Sanitizer builds of the standalone driver and edge_cases.c use gcc unless SANCC is set.
SANCC ?= gcc
WARN = -std=c99 -pedantic -Wall -Wextra -Werror -Wshadow
FLOATWARN = -Wdouble-promotion -Wfloat-conversion
# As nfgen's host builds (runtime/build.math_flags): -fno-math-errno where the world's C
# tests __NO_MATH_ERRNO__ (double boxes of exponent 2, 4), so that the libFuzzer targets
# take those lanes by square roots (derive/stable_lanes.py); the gcc sanitizer builds
# below keep the default, the Newton form.
MATHFLAGS = $(if $(shell grep -l __NO_MATH_ERRNO__ $(GEN)/nf_$(WORLD).c 2>/dev/null),-fno-math-errno,)
FUZZFLAGS = -g -O1 $(MATHFLAGS) -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
SANFLAGS = -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
# gcc leaves float-to-int overflow out of -fsanitize=undefined; clang has it in.
SANFLAGS += $(if $(findstring gcc,$(SANCC)),-fsanitize=float-cast-overflow,)
INC = -I$(GEN) -I$(RT) -I.
D = -DNF_WORLD_HEADER='"nf_$(WORLD).h"'
F = -DNF_WORLD_HEADER='"nf_$(WORLD)_float.h"' $(FLOATWARN)
# The float targets also link the double build: fuzz_eval.c compares V with it, and in a
# shaped world both take the float claims where its outputs fit float (fz_double.h).
DIFF = -DNF_FUZZ_DIFF -DNF_FUZZ_DIFF_HEADER='"nf_$(WORLD).h"' -DNF_FUZZ_DIFF_PREFIX=nf_$(WORLD)_
HDRS = nf_fuzz.h fz_decode.h fz_report.h fz_eval.h fz_controller.h fz_helpers.h fz_double.h $(RT)/nf_controller.h $(RT)/nf_strict_fp.h $(GEN)/nf_$(WORLD).h $(GEN)/nf_$(WORLD)_float.h

TARGETS = eval_double eval_float controller_double controller_float

all: $(addprefix $(OUT)/fuzz_,$(TARGETS))
san: $(addprefix $(OUT)/san_,$(TARGETS))
edge: $(OUT)/edge_double $(OUT)/edge_float

$(OUT):
	mkdir -p $(OUT)

# Library objects per flavour (fz: libFuzzer build, san: gcc sanitizers) and precision.
$(OUT)/fz_gen_d.o: $(GEN)/nf_$(WORLD).c $(HDRS) | $(OUT)
	$(CLANG) $(WARN) $(FUZZFLAGS) $(INC) $(D) -c $< -o $@
$(OUT)/fz_gen_f.o: $(GEN)/nf_$(WORLD)_float.c $(HDRS) | $(OUT)
	$(CLANG) $(WARN) $(FUZZFLAGS) $(INC) $(F) -c $< -o $@
$(OUT)/fz_ctl_d.o: $(RT)/nf_controller.c $(HDRS) | $(OUT)
	$(CLANG) $(WARN) $(FUZZFLAGS) $(INC) $(D) -c $< -o $@
$(OUT)/fz_ctl_f.o: $(RT)/nf_controller.c $(HDRS) | $(OUT)
	$(CLANG) $(WARN) $(FUZZFLAGS) $(INC) $(F) -c $< -o $@
$(OUT)/san_gen_d.o: $(GEN)/nf_$(WORLD).c $(HDRS) | $(OUT)
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(D) -c $< -o $@
$(OUT)/san_gen_f.o: $(GEN)/nf_$(WORLD)_float.c $(HDRS) | $(OUT)
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(F) -c $< -o $@
$(OUT)/san_ctl_d.o: $(RT)/nf_controller.c $(HDRS) | $(OUT)
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(D) -c $< -o $@
$(OUT)/san_ctl_f.o: $(RT)/nf_controller.c $(HDRS) | $(OUT)
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(F) -c $< -o $@
$(OUT)/san_main.o: standalone.c | $(OUT)
	$(SANCC) $(WARN) $(SANFLAGS) -c $< -o $@

# $(1): target, $(2): harness source, $(3): precision flags, $(4): d or f, $(5): extra objects
define target_rules
$(OUT)/fuzz_$(1): $(2) $(HDRS) $(OUT)/fz_gen_$(4).o $(OUT)/fz_ctl_$(4).o $(5:%=$(OUT)/fz_%.o)
	$(CLANG) $(WARN) $(FUZZFLAGS) $(INC) $(3) $$(filter %.c %.o,$$^) -o $$@ -lm
$(OUT)/san_$(1): $(2) $(HDRS) $(OUT)/san_gen_$(4).o $(OUT)/san_ctl_$(4).o $(5:%=$(OUT)/san_%.o) \
		$(OUT)/san_main.o
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(3) $$(filter %.c %.o,$$^) -o $$@ -lm
endef

$(eval $(call target_rules,eval_double,fuzz_eval.c,$(D),d,))
$(eval $(call target_rules,eval_float,fuzz_eval.c,$(F) $(DIFF),f,gen_d))
$(eval $(call target_rules,controller_double,fuzz_controller.c,$(D),d,))
$(eval $(call target_rules,controller_float,fuzz_controller.c,$(F) $(DIFF),f,gen_d))

$(OUT)/edge_double: edge_cases.c $(HDRS) $(OUT)/san_gen_d.o $(OUT)/san_ctl_d.o
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(D) $(filter %.c %.o,$^) -o $@ -lm
$(OUT)/edge_float: edge_cases.c $(HDRS) $(OUT)/san_gen_f.o $(OUT)/san_ctl_f.o
	$(SANCC) $(WARN) $(SANFLAGS) $(INC) $(F) $(filter %.c %.o,$^) -o $@ -lm

clean:
	rm -rf $(OUT)

.PHONY: all san edge clean
