# KLU for a cross target, compiled from Debian's SuiteSparse source package.
#
# Included by mk/target-*.mk (never for the host, which links Debian's binary
# libsuitesparse-dev). scripts/fetch-suitesparse.sh downloads and unpacks the
# source once into build/src/suitesparse (the same source for every target);
# this file compiles only the int32 real variants (klu_*, amd_*, colamd, btf_*)
# of SuiteSparse_config, AMD, COLAMD, BTF and KLU into one archive,
# $(BUILD)/klu/libklu_all.a, with the target's compiler and ARCH_CFLAGS.
#
# Flags that matter:
#   -ffp-contract=off  no fused multiply-add: the same roundings as x86-64, so
#                      results can be bit-identical across targets;
#   -DNTIMER -DNPRINT  SuiteSparse's own switches: no clock_gettime, no printf
#                      (the flight core has neither; bare metal has no clock).
# Input: BUILD, CC, AR, ARCH_CFLAGS. Output: KLU_CFLAGS, KLU_LIBS, KLU_DEPS.

SS_DIR := build/src/suitesparse
SS_STAMP := $(SS_DIR)/.gnc-fetched
KLU_DIR := $(BUILD)/klu
KLU_ARCHIVE := $(KLU_DIR)/libklu_all.a

# Module directories, and the sources compiled from each (SuiteSparse's own
# Lib/Makefiles name the same files; klu_dump.c is debug-only and empty here).
SS_CONFIG_SRC := SuiteSparse_config/SuiteSparse_config.c
SS_AMD_SRC := $(addprefix AMD/Source/amd_,$(addsuffix .c,aat 1 2 dump postorder defaults post_tree \
                order control info valid preprocess))
SS_COLAMD_SRC := COLAMD/Source/colamd.c
SS_BTF_SRC := $(addprefix BTF/Source/btf_,$(addsuffix .c,order maxtrans strongcomp))
SS_KLU_SRC := $(addprefix KLU/Source/,$(addsuffix .c,klu klu_kernel klu_dump klu_factor klu_free_numeric \
                klu_solve klu_scale klu_refactor klu_tsolve klu_diagnostics klu_sort klu_extract \
                klu_free_symbolic klu_defaults klu_analyze_given klu_analyze klu_memory))
SS_ALL_SRC := $(SS_CONFIG_SRC) $(SS_AMD_SRC) $(SS_COLAMD_SRC) $(SS_BTF_SRC) $(SS_KLU_SRC)
SS_OBJ := $(patsubst %.c,$(KLU_DIR)/obj/%.o,$(SS_ALL_SRC))

SS_INCDIRS := SuiteSparse_config AMD/Include COLAMD/Include BTF/Include KLU/Include
# -isystem: SuiteSparse's headers are not ours; they must not trip -Wconversion -Werror.
KLU_CFLAGS := $(addprefix -isystem $(SS_DIR)/,$(SS_INCDIRS))
KLU_LIBS := $(KLU_ARCHIVE)
# Made before any flight object (headers) and before any link (archive).
KLU_DEPS := $(KLU_ARCHIVE)
KLU_HEADERS := $(SS_STAMP)

# SuiteSparse's build uses -O3; -O2 matches the flight code and changes no
# rounding (GCC reassociates floating point only under -ffast-math).
SS_CFLAGS = -O2 -g -ffp-contract=off -fno-common -fstack-usage -fcallgraph-info=su \
            -DNTIMER $(ARCH_CFLAGS) $(addprefix -I$(SS_DIR)/,$(SS_INCDIRS))
# The int32 variants: AMD's -DDINT as in AMD/Lib/Makefile; KLU, BTF, COLAMD default
# to int. -DNPRINT where the module does not already set it itself (KLU does).
ss_defs = $(if $(findstring /AMD/,$(1)),-DDINT,) $(if $(findstring /KLU/,$(1)),,-DNPRINT)

$(SS_STAMP):
	./scripts/fetch-suitesparse.sh build

# The sources appear when the stamp is made.
$(addprefix $(SS_DIR)/,$(SS_ALL_SRC)): $(SS_STAMP) ;

$(KLU_DIR)/obj/%.o: $(SS_DIR)/%.c
	@mkdir -p $(dir $@)
	$(CC) $(SS_CFLAGS) $(call ss_defs,$<) -c $< -o $@

$(KLU_ARCHIVE): $(SS_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^
