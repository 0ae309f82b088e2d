# ijc_rt -- the two commands: `make run` and `make test`.  Everything else is optional.
SHELL := /bin/bash
.DEFAULT_GOAL := help

VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
PYTHON ?= python3
STAMP  := $(VENV)/.installed
CC     ?= cc
CSRC   := $(wildcard csrc/*.c)
CHDR   := $(wildcard csrc/*.h)
CSTRICT := -std=c99 -Wall -Wextra -Werror -pedantic -ffp-contract=off -Wdouble-promotion -Wshadow -Wstrict-prototypes
OUT    := out

.PHONY: help install run demo compare adaptive-report test test-c test-py lint-c sanitize clean distclean

help:  ## list the targets
	@echo "ijc_rt -- independent-joint-control runtime"
	@echo
	@echo "  make run       install (venv + C build) and run the default scenario; prints metrics, writes plots to $(OUT)/"
	@echo "  make test      install every tool, build, and run every test (strict C build, ASan+UBSan C driver, pytest in random order, fuzzing)"
	@echo
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | sort -u | \
	  awk 'BEGIN{FS=":.*## "}{printf "  make %-12s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml setup.py ijc_rt/core/_build.py $(CSRC) $(CHDR)
	@command -v $(PYTHON) >/dev/null || { echo "python3 not found"; exit 1; }
	@$(PYTHON) -c 'import venv, ensurepip' 2>/dev/null || { \
	  echo "installing python3-venv"; (apt-get update -qq && apt-get install -y -qq python3-venv) >/dev/null; }
	@command -v $(CC) >/dev/null || { \
	  echo "installing a C compiler"; (apt-get update -qq && apt-get install -y -qq gcc) >/dev/null; }
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --disable-pip-version-check -e '.[test,sweep,fmu]'
	@touch $@

install: $(STAMP)  ## create .venv and build the C core (double + float)

demo: $(STAMP)  ## single-joint demo: the three schemes and their equivalent regulators
	@mkdir -p $(OUT)
	$(PY) -m ijc_rt demo --plot $(OUT)/demo_single_joint.png

run: $(STAMP)  ## the default scenario (+ single-joint demo)
	@mkdir -p $(OUT)
	$(PY) -m ijc_rt demo --plot $(OUT)/demo_single_joint.png
	@if [ -f firmware_sim/scenarios/default.toml ]; then \
	  $(PY) -m ijc_rt run firmware_sim/scenarios/default.toml --plot $(OUT)/default.png; fi

compare: $(STAMP)  ## the ten-controller comparison study: out/compare/report.md + plots
	$(PY) -m ijc_rt compare --out $(OUT)/compare --quiet

adaptive-report: $(STAMP)  ## thesis experiments 5.2/5.3/5.4.1/5.4.2, adaptive controls 1/2/3 vs fixed gains: out/adaptive/report.md
	$(PY) -m ijc_rt adaptive-report --out $(OUT)/adaptive --quiet

lint-c:  ## compile csrc/ strictly (-Werror -pedantic, no FMA) in double and float
	@for p in "" "-DIJC_REAL_FLOAT"; do for f in $(CSRC); do \
	  $(CC) $(CSTRICT) $$p -c $$f -o /dev/null || exit 1; done; done
	@echo "lint-c: csrc/ clean with $(CSTRICT) (double and float)"

# csrc/ compiled once per precision under ASan + UBSan; every C driver links these objects
SAN_FLAGS := -std=c99 -Wall -Wextra -Werror -ffp-contract=off -g -O1 \
             -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -Icsrc
SAN_OBJ_double := $(patsubst csrc/%.c,build/san/double/%.o,$(CSRC))
SAN_OBJ_float  := $(patsubst csrc/%.c,build/san/float/%.o,$(CSRC))
SAN_OBJ := $(SAN_OBJ_double) $(SAN_OBJ_float)
build/san/double/%.o: csrc/%.c $(CHDR)
	@mkdir -p $(@D)
	@$(CC) $(SAN_FLAGS) -c $< -o $@
build/san/float/%.o: csrc/%.c $(CHDR)
	@mkdir -p $(@D)
	@$(CC) $(SAN_FLAGS) -DIJC_REAL_FLOAT -c $< -o $@

sanitize: $(SAN_OBJ)  ## C test driver under AddressSanitizer + UndefinedBehaviorSanitizer (double and float)
	@for p in double float; do \
	  d=""; [ $$p = float ] && d="-DIJC_REAL_FLOAT"; \
	  for t in test_core test_vsa test_relay; do \
	  $(CC) $(SAN_FLAGS) $$d tests/c/$$t.c $$([ $$p = float ] && echo '$(SAN_OBJ_float)' || echo '$(SAN_OBJ_double)') -lm -o build/$${t}_$$p || exit 1; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ./build/$${t}_$$p || exit 1; done; done

test-c: lint-c sanitize  ## the C-level checks

test-py: $(STAMP)  ## pytest only (random order; skips allowed outside make test)
	$(PY) -m pytest $(PYTEST_ARGS)

# make test = CI: every tool and extra installed first (test-deps, mk/test.mk), then a missing one is a
# failure (IJC_RT_REQUIRE_ALL=1), the same hypothesis profile as CI (ci), a printed random-order seed
test: export IJC_RT_REQUIRE_ALL := 1
test: export HYPOTHESIS_PROFILE = $(TEST_PROFILE)
test: PYTEST_ARGS = --randomly-seed=$(TEST_SEED) --continue-on-collection-errors
test: test-deps test-c test-seed test-py fuzz  ## everything CI runs: install every tool, C checks, pytest (random order), fuzzing

clean:  ## remove build products (keeps the venv)
	rm -rf build $(OUT) .pytest_cache .hypothesis ijc_rt/core/_core_*.so ijc_rt/core/_core_*.c ijc_rt/core/_core_*.o *.egg-info
	find . -name __pycache__ -prune -exec rm -rf {} +
	@rm -f $(STAMP)

distclean: clean  ## also remove the venv
	rm -rf $(VENV)

-include mk/*.mk
