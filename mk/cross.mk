# mk/cross.mk -- Cortex-M4F cross build of csrc/, the reference firmware
# (firmware_sim/mcu/) for QEMU mps2-an386, and processor-in-the-loop runs.
# Included by the main Makefile (-include mk/*.mk).

ARM_PREFIX ?= arm-none-eabi-
ARM_CC     := $(ARM_PREFIX)gcc
ARM_SIZE   := $(ARM_PREFIX)size
QEMU_ARM   ?= qemu-system-arm
XDIR       := build/cross
MCU        := firmware_sim/mcu
HOSTPY     := $(if $(wildcard $(PY)),$(PY),python3)

XARCH   := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
# -ffp-contract=off: no fused multiply-add (the host float build has none either);
# -fno-math-errno: sqrtf is the VSQRT.F32 instruction.
XCOMMON := $(XARCH) -std=c99 -ffreestanding -O2 -g -DIJC_REAL_FLOAT -ffp-contract=off \
           -fno-math-errno -ffunction-sections -fdata-sections -fstack-usage \
           -Wall -Wextra -Werror -Wdouble-promotion -Wshadow -Wstrict-prototypes \
           -I$(MCU)/include -Icsrc -I$(MCU)
XCORE   := $(XCOMMON) -pedantic -fno-reorder-blocks -fno-thread-jumps
# -O2 for the sources of the budgeted periods (docs/porting.md: the servo step,
# the adaptive RLS path); every other csrc/ source (the PI / limiter / filter /
# VSA blocks, ijc_exp) is compiled for size.  IJC_COLD functions are -Os anyway.
XSPEED  ?= ijc_servo ijc_rls
xopt     = $(if $(filter $(1),$(XSPEED)),,-Os)
XLDFLAGS := $(XARCH) -nostdlib -nostartfiles -T $(MCU)/link.ld -Wl,--gc-sections -Wl,--no-warn-rwx-segments

# every csrc/ source, unchanged (override XCSRC only to bisect a broken source)
XCSRC    ?= $(CSRC)
CORE_OBJ := $(patsubst csrc/%.c,$(XDIR)/core/%.o,$(XCSRC))
FW_SRC   := startup semihost proto main probe adapt vsa_fw relay_fw libc_min libm_min
FW_OBJ   := $(patsubst %,$(XDIR)/fw/%.o,$(FW_SRC))
FW_HDR   := $(wildcard $(MCU)/*.h $(MCU)/include/*.h)
FW_ELFS  := $(XDIR)/fw_semihost.elf $(XDIR)/fw_uart.elf
PLUGIN   := $(XDIR)/insn_window.so

.PHONY: cross cross-fw cross-flags cross-toolchain cross-report pil
.SECONDARY: $(CORE_OBJ) $(FW_OBJ) $(XDIR)/fw/transport_semihost.o $(XDIR)/fw/transport_uart.o

cross-toolchain:  ## (internal) apt-install gcc-arm-none-eabi + qemu-system-arm when missing
	@if ! command -v $(ARM_CC) >/dev/null 2>&1 || ! command -v $(QEMU_ARM) >/dev/null 2>&1; then \
	  S=""; [ "$$(id -u)" = 0 ] || S=sudo; $$S apt-get update -qq; \
	  P=$$(apt-get -s install --no-install-recommends gcc-arm-none-eabi qemu-system-arm 2>/dev/null | awk '/^Inst /{print $$2}'); \
	  Z=$$(apt-cache show --no-all-versions $$P 2>/dev/null | awk '/^Installed-Size:/{s+=$$2} /^Size:/{d+=$$2} \
	    END{printf "%.0f MB to download, %.0f MB on disk", d/1e6, s*1024/1e6}'); \
	  echo "cross: installing the Cortex-M4F toolchain and emulator with apt (--no-install-recommends):" \
	    "$$(echo $$P | wc -w) packages ($$(echo $$P)), $$Z"; \
	  DEBIAN_FRONTEND=noninteractive \
	    $$S apt-get install -y -qq --no-install-recommends gcc-arm-none-eabi qemu-system-arm >/dev/null \
	  || { echo "cross: toolchain install failed"; exit 1; }; fi
	@command -v $(CC) >/dev/null 2>&1 || { S=""; [ "$$(id -u)" = 0 ] || S=sudo; \
	  $$S apt-get update -qq && $$S apt-get install -y -qq gcc >/dev/null; }

$(XDIR)/core/%.o: csrc/%.c $(CHDR) $(FW_HDR) mk/cross.mk | cross-toolchain
	@mkdir -p $(@D)
	$(ARM_CC) $(XCORE) $(call xopt,$*) -c $< -o $@

$(XDIR)/fw/libc_min.o: XEXTRA := -fno-tree-loop-distribute-patterns
$(XDIR)/fw/%.o: $(MCU)/%.c $(CHDR) $(FW_HDR) mk/cross.mk | cross-toolchain
	@mkdir -p $(@D)
	$(ARM_CC) $(XCOMMON) $(XEXTRA) -c $< -o $@

$(XDIR)/fw_%.elf: $(CORE_OBJ) $(FW_OBJ) $(XDIR)/fw/transport_%.o $(MCU)/link.ld
	$(ARM_CC) $(XLDFLAGS) -Wl,-Map=$(XDIR)/fw_$*.map -o $@ $(FW_OBJ) $(XDIR)/fw/transport_$*.o $(CORE_OBJ) -lgcc

$(XDIR)/sizes.o: $(MCU)/sizes.c $(CHDR) $(FW_HDR) | cross-toolchain
	@mkdir -p $(@D)
	$(ARM_CC) $(XCOMMON) -c $< -o $@

# the same sizes with the RLS storage sized to one model (N = 3): model 2 -> 3,
# model 3 -> 2N+1 = 7, model 1 -> 2+3N = 11 parameters (never linked)
XSIZES_RLS := $(XDIR)/sizes_rls3.o $(XDIR)/sizes_rls7.o $(XDIR)/sizes_rls11.o
$(XDIR)/sizes_rls%.o: $(MCU)/sizes.c $(CHDR) $(FW_HDR) | cross-toolchain
	@mkdir -p $(@D)
	$(ARM_CC) $(XCOMMON) -DIJC_RLS_MAX=$* -c $< -o $@

$(PLUGIN): $(MCU)/plugin/insn_window.c | cross-toolchain
	@mkdir -p $(@D)
	$(CC) -std=c99 -O2 -Wall -Wextra -Werror -shared -fPIC -o $@ $<

cross-fw: $(FW_ELFS) $(XDIR)/sizes.o $(XSIZES_RLS) $(PLUGIN)  ## (internal) build the firmware images and the instruction-count plugin only

# instruction counts per servo step (schemes + adaptive models 1/2/3) for the report:
# one counted PIL smoke run (~2 s), redone when the firmware or the host build changes
ICOUNTS := $(XDIR)/icounts.json
$(ICOUNTS): $(FW_ELFS) $(PLUGIN) $(wildcard ijc_rt/pil/*.py) $(STAMP)
	@$(PY) -m ijc_rt.pil --smoke --counts-only --steps 600 >/dev/null

cross: cross-fw $(ICOUNTS) cross-export  ## Cortex-M4F build of csrc/ + firmware (warning-free, also with an exported joint_config.h) and the size/stack/state/instruction report
	@$(HOSTPY) $(MCU)/report.py $(XDIR)

cross-report: cross-fw $(ICOUNTS)  ## print the flash/RAM/stack/state-per-servo/instructions report (checks the budgets)
	@$(HOSTPY) $(MCU)/report.py $(XDIR)

pil: $(STAMP) cross-fw  ## PIL: smoke run of each scheme and adaptive model vs host float (instruction counts), then the thesis scenarios on the emulated MCU
	$(PY) -m ijc_rt.pil --smoke
	@for f in firmware_sim/scenarios/thesis_*.toml; do $(PY) -m ijc_rt run $$f --target pil --quiet || exit 1; done

cross-flags:  ## (internal) print the compiler flags used for csrc/ on the target (-Os is added for the sources not in XSPEED)
	@echo $(ARM_CC) $(XCORE)
