/*
 * semihost.c -- the ARM semihosting shim (no newlib): one `bkpt 0xAB` call
 * with the operation in r0 and the parameter block in r1.  Used for the
 * default transport (SYS_READ / SYS_WRITE on ":tt", i.e. the emulator's
 * stdin/stdout) and, with every transport, to stop the emulator (SYS_EXIT).
 */
#include <stdint.h>
#include "fw.h"

#define SYS_OPEN  0x01
#define SYS_WRITE 0x05
#define SYS_READ  0x06
#define SYS_EXIT_EXTENDED 0x20
#define ADP_Stopped_ApplicationExit 0x20026u
#define ADP_Stopped_RunTimeErrorUnknown 0x20023u

static int32_t sh_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static int32_t sh_open(const char *name, uint32_t mode, uint32_t len)
{
    uint32_t blk[3];
    blk[0] = (uint32_t)(uintptr_t)name;
    blk[1] = mode;
    blk[2] = len;
    return sh_call(SYS_OPEN, blk);
}

static int32_t fd_in = -1, fd_out = -1;

void sh_init(void)
{
    fd_in = sh_open(":tt", 0u, 3u);   /* mode 0 = "r" */
    fd_out = sh_open(":tt", 4u, 3u);  /* mode 4 = "w" */
}

/* Reads at least one byte (up to max); returns 0 at end of input. */
uint32_t sh_read(uint8_t *buf, uint32_t max)
{
    uint32_t blk[3];
    int32_t left;
    blk[0] = (uint32_t)fd_in;
    blk[1] = (uint32_t)(uintptr_t)buf;
    blk[2] = max;
    left = sh_call(SYS_READ, blk);        /* returns the number NOT read */
    if (left < 0 || (uint32_t)left > max) return 0u;
    return max - (uint32_t)left;
}

void sh_write(const uint8_t *buf, uint32_t n)
{
    while (n) {   /* loop on short writes */
        uint32_t blk[3];
        int32_t left;
        blk[0] = (uint32_t)fd_out;
        blk[1] = (uint32_t)(uintptr_t)buf;
        blk[2] = n;
        left = sh_call(SYS_WRITE, blk);
        if (left < 0 || (uint32_t)left >= n) return;   /* error or no progress */
        buf += n - (uint32_t)left;
        n = (uint32_t)left;
    }
}

__attribute__((noreturn)) void fw_exit(int code)
{
    uint32_t blk[2];
    blk[0] = ADP_Stopped_ApplicationExit;
    blk[1] = (uint32_t)code;
    for (;;) (void)sh_call(SYS_EXIT_EXTENDED, blk);
}

__attribute__((noreturn)) void fw_fault(int exc)
{
    fw_exit(100 + exc);
}
