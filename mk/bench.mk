# Benchmarks (never part of `make test`).  The peers are optional installs for the
# benchmark only; one that cannot be installed is reported as unavailable.
BENCH_PEERS ?= simple-pid control roboticstoolbox-python

.PHONY: bench bench-smoke bench-peers

bench-peers: $(STAMP)
	@for p in $(BENCH_PEERS); do \
	  $(PIP) install -q --disable-pip-version-check $$p >/dev/null 2>&1 \
	    || echo "bench: peer $$p could not be installed (reported as unavailable)"; done

bench: $(STAMP) bench-peers  ## benchmarks vs simple-pid / python-control / Robotics Toolbox -> bench/results.json
	$(PY) bench/run.py --out bench/results.json
	$(MAKE) --no-print-directory bench-sweep

bench-smoke: $(STAMP)  ## the benchmark suite at tiny sizes (checks it runs; timings meaningless)
	@mkdir -p $(OUT)
	$(PY) bench/run.py --smoke --out $(OUT)/bench_smoke.json

# The sweep engine against a plain batched run of the same scenarios in one process (the ratio,
# target >= 0.80), then the Dask scaling as work per CPU-second with the load printed (n scenarios,
# in process / 1 / 2 workers per chunk size); rewrites the generated region of bench/README.md.
SWEEP_BENCH_N ?= 10000
SWEEP_BENCH_CHUNKS ?= 250 500 1000
.PHONY: bench-sweep
bench-sweep: $(STAMP)  ## sweep engine / batched-run ratio, then Dask work per CPU-s (1 vs 2 workers) -> bench/sweep_dask.json + README region
	$(PY) bench/sweep_engine.py --repeat 3
	$(PY) bench/sweep_dask.py --n $(SWEEP_BENCH_N) --chunk $(SWEEP_BENCH_CHUNKS) --out bench/sweep_dask.json
	$(PY) bench/sweep_dask.py --readme bench/sweep_dask.json
