/*
 * probe.c -- instruction-count window markers.
 *
 * Each marker is a distinct, never-inlined function (a volatile store of its
 * own id keeps identical-code folding from merging them).  The QEMU plugin
 * opens a window when execution enters a *_begin marker and closes it when it
 * enters the matching *_end marker; the host subtracts the empty-window
 * overhead measured at boot (a begin/end pair with nothing between).
 * Cost when not instrumented: a few instructions per marker.
 */
#include "fw.h"

volatile uint32_t pil_probe_mark;

__attribute__((noinline)) void pil_probe_step_begin(void) { pil_probe_mark = 1u; }
__attribute__((noinline)) void pil_probe_step_end(void) { pil_probe_mark = 2u; }
__attribute__((noinline)) void pil_probe_frame_begin(void) { pil_probe_mark = 3u; }
__attribute__((noinline)) void pil_probe_frame_end(void) { pil_probe_mark = 4u; }
__attribute__((noinline)) void pil_probe_init_begin(void) { pil_probe_mark = 5u; }
__attribute__((noinline)) void pil_probe_init_end(void) { pil_probe_mark = 6u; }
