# mk/fuzz.mk -- coverage-guided fuzzing of the C entry points (libFuzzer +
# ASan + UBSan, clang from Debian) and a line/branch coverage report of csrc/.
# Included by the main Makefile (-include mk/*.mk).
#
#   make fuzz            every target for FUZZ_TIME_<target> s (5-30; FUZZ_SECONDS=N for all), FUZZ_JOBS (2) at a time; part of `make test`
#   make fuzz-coverage   replay the corpora with an instrumented build: llvm-cov report of csrc/
#   make fuzz-corpus     merge the new inputs that reach new coverage into tests/fuzz/corpus/
#
# Targets: servo (fixed-gain schemes, float), adapt (adaptive scheme, float),
# rls (estimator, double), proto (firmware frame decoder, firmware_sim/mcu/proto.c),
# pi / sat (stand-alone PI and saturation blocks, float), vsa (VSA command block, double).
# A finding is any sanitizer report or an abort() of the harness (non-finite or
# out-of-limit output, a state change on a faulting step, an accepted config
# that faults on benign input); the crash input is written to build/fuzz/.

# seconds per target.  The checked-in corpus holds the coverage: in a 40 s run from it (fixed seed,
# fresh clone) servo, proto, pi, sat and vsa reached no new edge (new features: 2, 0, 0, 2, 16),
# adapt 1 new edge (50 features) and rls 2 (20 features); the inputs of that run are merged into the
# corpus (make fuzz-corpus).  The two still exploring keep 30 s, the saturated ones run shorter.
# FUZZ_SECONDS=N gives every target N seconds (exploratory runs: FUZZ_SECONDS=600 FUZZ_SEED=0).
FUZZ_TIME_servo ?= 15
FUZZ_TIME_adapt ?= 30
FUZZ_TIME_rls   ?= 30
FUZZ_TIME_proto ?= 5
FUZZ_TIME_pi    ?= 5
FUZZ_TIME_sat   ?= 5
FUZZ_TIME_vsa   ?= 15
# a fixed seed makes the bounded run in `make test` repeatable on the same corpus (what CI runs is
# what was run here); FUZZ_SEED=0 draws a random seed for exploratory runs
FUZZ_SEED    ?= 1
FUZZ_CC      ?= clang
FUZZ_TARGETS := servo adapt rls proto pi sat vsa
FDIR         := build/fuzz
FUZZ_CFLAGS  := -std=c99 -g -O1 -ffp-contract=off -fno-omit-frame-pointer -Icsrc -Itests/fuzz -Ifirmware_sim/mcu
FUZZ_SAN     := -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_COV     := -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping
FUZZ_SRC_servo := tests/fuzz/fuzz_servo.c $(CSRC)
FUZZ_SRC_adapt := tests/fuzz/fuzz_servo.c $(CSRC)
FUZZ_SRC_rls   := tests/fuzz/fuzz_rls.c $(CSRC)
FUZZ_SRC_proto := tests/fuzz/fuzz_proto.c firmware_sim/mcu/proto.c
FUZZ_SRC_pi    := tests/fuzz/fuzz_pi.c $(CSRC)
FUZZ_SRC_sat   := tests/fuzz/fuzz_sat.c $(CSRC)
FUZZ_SRC_vsa   := tests/fuzz/fuzz_vsa.c $(CSRC)
FUZZ_DEF_servo := -DIJC_REAL_FLOAT
FUZZ_DEF_adapt := -DIJC_REAL_FLOAT -DFUZZ_ADAPTIVE
FUZZ_DEF_rls   :=
FUZZ_DEF_proto :=
FUZZ_DEF_pi    := -DIJC_REAL_FLOAT
FUZZ_DEF_sat   := -DIJC_REAL_FLOAT
FUZZ_DEF_vsa   :=

.PHONY: fuzz fuzz-bins fuzz-coverage fuzz-corpus fuzz-toolchain

fuzz-toolchain:  ## (internal) apt-install clang (libFuzzer runtime) and llvm (llvm-cov) when missing
	@if ! command -v $(FUZZ_CC) >/dev/null 2>&1 || ! command -v llvm-profdata >/dev/null 2>&1; then \
	  echo "fuzz: installing clang llvm (apt)"; S=""; [ "$$(id -u)" = 0 ] || S=sudo; \
	  $$S apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$S apt-get install -y -qq clang llvm >/dev/null \
	  || { echo "fuzz: clang install failed"; exit 1; }; fi

$(FDIR)/fuzz_%: tests/fuzz/*.c tests/fuzz/*.h $(CSRC) $(CHDR) firmware_sim/mcu/proto.c firmware_sim/mcu/proto.h mk/fuzz.mk | fuzz-toolchain
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_SAN) $(FUZZ_DEF_$*) $(FUZZ_SRC_$*) -lm -o $@

$(FDIR)/cov_%: tests/fuzz/*.c tests/fuzz/*.h $(CSRC) $(CHDR) firmware_sim/mcu/proto.c firmware_sim/mcu/proto.h mk/fuzz.mk | fuzz-toolchain
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_COV) $(FUZZ_DEF_$*) $(FUZZ_SRC_$*) -lm -o $@

# the runs go FUZZ_JOBS at a time (one core each: libFuzzer is single-threaded, so a target gets the
# same executions per second as alone on an idle machine), longest first: 105 s of fuzzing in ~55 s
# on 2 cores.  The builds go FUZZ_JOBS at a time too.  FUZZ_JOBS=1: one after the other.
FUZZ_JOBS  ?= 2
FUZZ_ORDER := adapt rls servo vsa proto pi sat
FUZZ_BINS  := $(patsubst %,$(FDIR)/fuzz_%,$(FUZZ_TARGETS))
FUZZ_RUNS  := $(patsubst %,fuzz-run-%,$(filter $(FUZZ_TARGETS),$(FUZZ_ORDER)) $(filter-out $(FUZZ_ORDER),$(FUZZ_TARGETS)))
.SECONDARY: $(FUZZ_BINS)

fuzz:  ## libFuzzer + ASan/UBSan on servo, adaptive loop, RLS, frame decoder, PI, saturation, VSA (FUZZ_TIME_<target> s each, or FUZZ_SECONDS; FUZZ_JOBS at a time)
	@$(MAKE) --no-print-directory -j$(FUZZ_JOBS) fuzz-bins
	@$(MAKE) --no-print-directory -s -j$(FUZZ_JOBS) -O $(FUZZ_RUNS)
	@echo "fuzz: no findings"

fuzz-bins: $(FUZZ_BINS)  ## (internal) the seven instrumented fuzzing binaries
	@:

# one target's bounded run (not .PHONY: make matches no pattern rule for a phony target)
fuzz-run-%: $(FDIR)/fuzz_%
	@t=$*; s=$(or $(FUZZ_SECONDS),$(FUZZ_TIME_$*)); \
	  mkdir -p $(FDIR)/work/$$t tests/fuzz/corpus/$$t; \
	  ./$(FDIR)/fuzz_$$t -max_total_time=$$s -seed=$(FUZZ_SEED) -timeout=10 -rss_limit_mb=2048 -max_len=512 \
	    -artifact_prefix=$(FDIR)/crash_$$t- -print_final_stats=1 \
	    $(FDIR)/work/$$t tests/fuzz/corpus/$$t > $(FDIR)/log_$$t.txt 2>&1 \
	  || { tail -40 $(FDIR)/log_$$t.txt; echo "fuzz: FINDING in target $$t (input in $(FDIR)/crash_$$t-*)"; exit 1; }; \
	  printf "fuzz %-6s %10s executions in %ss, corpus %s inputs, %s\n" $$t \
	    "$$(grep -o 'stat::number_of_executed_units: *[0-9]*' $(FDIR)/log_$$t.txt | grep -o '[0-9]*$$')" \
	    $$s "$$(ls $(FDIR)/work/$$t tests/fuzz/corpus/$$t | wc -l)" \
	    "$$(grep -o 'cov: [0-9]* ft: [0-9]*' $(FDIR)/log_$$t.txt | tail -1)"

fuzz-corpus:  ## merge the fuzzing inputs that reach new coverage into tests/fuzz/corpus/ (-merge=1)
	@for t in $(FUZZ_TARGETS); do $(MAKE) -s $(FDIR)/fuzz_$$t; mkdir -p tests/fuzz/corpus/$$t $(FDIR)/work/$$t; \
	  ./$(FDIR)/fuzz_$$t -merge=1 -max_len=512 tests/fuzz/corpus/$$t $(FDIR)/work/$$t > $(FDIR)/merge_$$t.txt 2>&1 || exit 1; \
	  echo "corpus $$t: $$(ls tests/fuzz/corpus/$$t | wc -l) inputs"; done

fuzz-coverage: $(patsubst %,$(FDIR)/cov_%,$(FUZZ_TARGETS))  ## line + branch coverage of csrc/ reached by the fuzz corpora (llvm-cov)
	@rm -f $(FDIR)/*.profraw
	@for t in $(FUZZ_TARGETS); do mkdir -p $(FDIR)/work/$$t tests/fuzz/corpus/$$t; \
	  LLVM_PROFILE_FILE=$(FDIR)/$$t.profraw ./$(FDIR)/cov_$$t -runs=0 tests/fuzz/corpus/$$t $(FDIR)/work/$$t \
	    > $(FDIR)/covrun_$$t.txt 2>&1 || exit 1; done
	@llvm-profdata merge -sparse $(FDIR)/*.profraw -o $(FDIR)/fuzz.profdata
	@llvm-cov report $(FDIR)/cov_servo -object $(FDIR)/cov_adapt -object $(FDIR)/cov_rls \
	  -object $(FDIR)/cov_pi -object $(FDIR)/cov_sat -object $(FDIR)/cov_vsa \
	  -instr-profile=$(FDIR)/fuzz.profdata $(CSRC)
