# The rig against its bare plant kernel at batch 1 / 10 / 100 / 1000 / 3000, in one process
# (bench/kernel_speed.py); rewrites the generated table of README.md from bench/kernel_speed.json.
.PHONY: bench-kernel
bench: bench-kernel
bench-kernel: $(STAMP)  ## rig vs bare compiled kernel ratio table -> bench/kernel_speed.json + README region
	$(PY) bench/kernel_speed.py --out bench/kernel_speed.json
	$(PY) bench/kernel_speed.py --readme bench/kernel_speed.json
