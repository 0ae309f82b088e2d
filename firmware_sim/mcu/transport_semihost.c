/* transport_semihost.c -- byte stream over ARM semihosting (emulator stdin/stdout).
 * Fast lockstep transport for processor-in-the-loop runs; not a port driver. */
#include "fw.h"

const uint8_t tr_id = 1u;

void tr_init(void) { sh_init(); }

uint32_t tr_read(uint8_t *buf, uint32_t max)
{
    return sh_read(buf, max);   /* short reads are normal: the caller loops */
}

void tr_write(const uint8_t *buf, uint32_t n) { sh_write(buf, n); }
