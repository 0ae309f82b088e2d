# mk/test.mk -- what `make test` installs and checks before pytest runs, its order seed, and the
# thorough run.  Included by the main Makefile (-include mk/*.mk); the `test` target is there.
#
#   make test                      the order seed is drawn and printed; TEST_SEED=N repeats an order
#   make test-deps                 install every tool and extra of make test, then check each one
#   make test-thorough             make test's pytest with HYPOTHESIS_PROFILE=thorough (20x the examples)
#   make test TEST_WORKERS=N       pytest on N processes (pytest-xdist; default 2, 0 = in this process)

# drawn once per make run (":=" freezes it), printed before pytest starts
TEST_SEED    ?= $(shell od -An -N4 -tu4 /dev/urandom | tr -d ' ')
TEST_SEED    := $(TEST_SEED)
# the hypothesis profile of make test and CI (tests/conftest.py): one profile, derandomized
TEST_PROFILE ?= ci
# what the tests import beyond the runtime deps: the [test] extra (which includes [sweep])
TEST_MODULES := pytest pytest_randomly xdist hypothesis scipy matplotlib control sympy dask distributed pyarrow
# the tools: host C compiler, cross compiler + emulator (PIL, cross report), clang + llvm (fuzzing)
TEST_TOOLS    = $(CC) make $(ARM_CC) $(QEMU_ARM) $(FUZZ_CC) llvm-profdata llvm-cov

# pytest on TEST_WORKERS processes (pytest-xdist): one work unit per test module, the modules that
# drive make in build/ share one (tests/conftest.py: BUILD_TREE); the units are dealt in the order
# pytest-randomly drew (--no-loadscope-reorder: not largest first); the order seed is every worker's,
# each worker's sequence is written to build/test-order/<worker>.txt (replay one:
# pytest -p no:randomly $$(cat build/test-order/gw0.txt)).  The measured split: tests/README.md.
TEST_WORKERS ?= 2
TEST_XDIST    = -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder
test: PYTEST_ARGS += $(TEST_XDIST)

.PHONY: test-deps test-seed test-thorough

test-deps: $(STAMP) cross-toolchain fuzz-toolchain  ## install every tool and extra make test needs, then check each (a missing one is named, exit 1)
	@missing=""; for t in $(TEST_TOOLS); do command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	  [ -z "$$missing" ] || { echo "test-deps: still missing after the install steps:$$missing"; exit 1; }
	@$(PY) -c 'import importlib.util as u, sys; \
	  m = [n for n in sys.argv[1:] if u.find_spec(n) is None]; \
	  m and sys.exit("test-deps: python modules missing from $(VENV) (pip install -e .[test]): " + " ".join(m)); \
	  import firmware_sim.ckernel as k; \
	  k.AVAILABLE or sys.exit("test-deps: the compiled plant kernel firmware_sim._stanford_c was not built (pip install -e . builds it)")' \
	  $(TEST_MODULES)
	@echo "test-deps: every tool ($(TEST_TOOLS)), python extra and the compiled kernel present"

test-seed:
	@echo "pytest: random order, seed $(TEST_SEED) (the same shuffle again: make test TEST_SEED=$(TEST_SEED)); hypothesis profile $(TEST_PROFILE); $(TEST_WORKERS) workers (the sequence each one ran: build/test-order/<worker>.txt)"

test-thorough: export IJC_RT_REQUIRE_ALL := 1
test-thorough: export HYPOTHESIS_PROFILE := thorough
test-thorough: test-deps test-seed  ## make test's pytest with 20x the hypothesis examples (long; not part of make test)
	$(PY) -m pytest --randomly-seed=$(TEST_SEED) --continue-on-collection-errors $(TEST_XDIST)
