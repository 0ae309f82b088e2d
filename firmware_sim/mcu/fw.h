/* fw.h -- firmware-internal declarations (startup, semihosting, transport, probes). */
#ifndef IJC_FW_H
#define IJC_FW_H
#include <stdint.h>

#ifndef FW_MAX_JOINTS
#define FW_MAX_JOINTS 12          /* servos the firmware can hold (static RAM; <= 32) */
#endif

/* startup.c */
uint32_t fw_stack_used(void);     /* stack high-water mark since reset [bytes] */

/* semihost.c */
void     sh_init(void);
uint32_t sh_read(uint8_t *buf, uint32_t max);
void     sh_write(const uint8_t *buf, uint32_t n);
__attribute__((noreturn)) void fw_exit(int code);
__attribute__((noreturn)) void fw_fault(int exc);

/* transport_*.c: one byte-stream driver is linked into each image.
 * tr_read blocks until at least one byte is available and returns how many
 * were stored (<= max), or 0 when the input has ended. */
void     tr_init(void);
uint32_t tr_read(uint8_t *buf, uint32_t max);
void     tr_write(const uint8_t *buf, uint32_t n);
extern const uint8_t tr_id;       /* 1 = semihosting, 2 = CMSDK UART */

/* probe.c: empty marker functions whose entry addresses delimit the windows
 * counted by the instruction-counting plugin (plugin/insn_window.c). */
void pil_probe_step_begin(void);
void pil_probe_step_end(void);
void pil_probe_frame_begin(void);
void pil_probe_frame_end(void);
void pil_probe_init_begin(void);
void pil_probe_init_end(void);
#endif
