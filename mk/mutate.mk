# mk/mutate.mk -- mutation testing: do the tests fail when the code is wrong?
# Included by the main Makefile (-include mk/*.mk).  Long runs, NOT part of `make test`.
#
#   make mutate-c    universalmutator over csrc/*.c; oracle: the C drivers (plain build, then
#                    ASan+UBSan for what survives), then the block's fast pytest files
#   make mutate-py   mutmut over the Python modules that hold the claims, per group
#                    ([tool.ijc_mutation.groups] of pyproject.toml: modules + their oracle tests)
#   make mutate      both
#
#   MUTATE_FILES=csrc/ijc_pi.c    a subset (mutate-c: csrc files; mutate-py: module paths)
#   make -j2 mutate-c             workers (or MUTATE_JOBS=2); default 1
#   MUTATE_SAMPLE=300             at most this many mutants per file/module, fixed seed (0: all)
#   MUTATE_FRESH=1                discard earlier results (default: resume; survivors re-run)
#   MUTATE_FOCUS=ijc_rls.c=155-167+365-398   plus MUTATE_FOCUS_N (60) mutants from these lines
#                                 (the sample weighted toward the step/update code)
#   MUTATE_ONLY=ijc_rls.c=3356+3357   run just these mutants again (universalmutator ids, as in
#                                 survivors.txt), whatever the sample; the other results are kept
#   MUTATE_REPORT_ONLY=1          no run: rewrite the summary and the table from the results kept
#   MUTATE_PYTEST=0               C drivers only (a first quick pass; the score counts only with
#                                 the pytest stage, the default, which re-runs the survivors)
#
# Results: out/mutation/c/{summary.json,survivors.txt,results.jsonl}, out/mutation/py/...;
# the scores and the date are written into the generated section of tests/README.md.
# Equivalent mutants, with the reason: tools/mutation/equivalent_c.txt, equivalent_py.txt.
# Everything runs under `nice -n $(MUTATE_NICE)` (the machine is shared).

MUTATE_FILES  ?=
MUTATE_SAMPLE ?= 0
MUTATE_FRESH  ?=
MUTATE_PYTEST ?= 1
MUTATE_FOCUS  ?=
MUTATE_REPORT_ONLY ?=
MUTATE_FOCUS_N ?= 60
MUTATE_ONLY   ?=
MUTATE_NICE   ?= 15
MUTATE_JOBS   ?= $(or $(patsubst -j%,%,$(filter -j%,$(MAKEFLAGS))),1)
MUT_STAMP     := $(VENV)/.mutation-tools
MUT_OUT       := $(OUT)/mutation

.PHONY: mutate mutate-c mutate-py mutation-tools sanitize-mutants

# the [mutation] extra of pyproject.toml, installed into the venv without rebuilding the package
$(MUT_STAMP): $(STAMP) pyproject.toml
	$(PY) -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml','rb'))['project']['optional-dependencies']['mutation']))" \
	  | xargs $(PIP) install -q --disable-pip-version-check
	@# comby (a universalmutator dependency) pulls the PyPI `typing` backport: on Python 3 it
	@# shadows the standard library's typing for anything that puts site-packages first on
	@# PYTHONPATH (tests/test_installed_wheel.py does), and comby works without it
	@$(PIP) uninstall -y -q typing >/dev/null 2>&1 || true
	@touch $@

mutation-tools: $(MUT_STAMP)  ## (internal) install the [mutation] extra (universalmutator, mutmut)

mutate-c: $(MUT_STAMP)  ## mutation score of csrc/*.c (universalmutator; long): out/mutation/c/, tests/README.md
	PATH="$(abspath $(VENV))/bin:$$PATH" nice -n $(MUTATE_NICE) $(PY) tools/mutation/c_mutate.py \
	  --files "$(MUTATE_FILES)" -j $(MUTATE_JOBS) --sample $(MUTATE_SAMPLE) --out $(MUT_OUT)/c \
	  $(if $(MUTATE_FRESH),--fresh) $(if $(filter 0,$(MUTATE_PYTEST)),--no-pytest) \
	  $(if $(MUTATE_FOCUS),--focus "$(MUTATE_FOCUS)" --focus-n $(MUTATE_FOCUS_N)) \
	  $(if $(MUTATE_REPORT_ONLY),--report-only) $(if $(MUTATE_ONLY),--only "$(MUTATE_ONLY)")
	$(PY) tools/mutation/readme.py

mutate-py: $(MUT_STAMP)  ## mutation score of the claim-holding Python modules (mutmut; long): out/mutation/py/, tests/README.md
	PATH="$(abspath $(VENV))/bin:$$PATH" nice -n $(MUTATE_NICE) $(PY) tools/mutation/py_mutate.py \
	  --files "$(MUTATE_FILES)" -j $(MUTATE_JOBS) --sample $(MUTATE_SAMPLE) --out $(MUT_OUT)/py \
	  $(if $(MUTATE_FRESH),--fresh) $(if $(MUTATE_REPORT_ONLY),--report-only)
	$(PY) tools/mutation/readme.py

mutate: mutate-c mutate-py  ## both mutation runs

# the drivers of the tests written for surviving mutants (tests/c/test_mutants.c and every
# tests/c/test_mutants_<block>.c) run with the other C drivers
MUT_DRIVERS := $(wildcard tests/c/test_mutants*.c)
sanitize: sanitize-mutants
sanitize-mutants: $(SAN_OBJ)
	@for p in double float; do \
	  d=""; [ $$p = float ] && d="-DIJC_REAL_FLOAT"; \
	  for t in $(MUT_DRIVERS); do n=$$(basename $$t .c); \
	  $(CC) $(SAN_FLAGS) $$d $$t $$([ $$p = float ] && echo '$(SAN_OBJ_float)' || echo '$(SAN_OBJ_double)') -lm -o build/$${n}_$$p || exit 1; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ./build/$${n}_$$p || exit 1; done; done
