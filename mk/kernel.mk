# The compiled Stanford kernel (firmware_sim._stanford_c): its rebuild triggers and its benchmark.
# The rig against its bare plant kernel at batch 1 / 10 / 100 / 1000 / 3000, in one process
# (bench/kernel_speed.py); rewrites the generated table of README.md from bench/kernel_speed.json.
.PHONY: bench-kernel
bench: bench-kernel
bench-kernel: $(STAMP)  ## rig vs bare compiled kernel ratio table -> bench/kernel_speed.json + README region
	$(PY) bench/kernel_speed.py --out bench/kernel_speed.json
	$(PY) bench/kernel_speed.py --readme bench/kernel_speed.json

# the compiled plant kernel and the fused period are built by the same install step as the C core
$(STAMP): firmware_sim/_build_kernel.py firmware_sim/_stanford_closed_c.c firmware_sim/_fused_period.c
