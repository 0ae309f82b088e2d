/*
 * insn_window.c -- QEMU TCG plugin: exact count of guest instructions executed
 * between pairs of marker addresses (the firmware's pil_probe_* functions).
 *
 * Debian's qemu-system-arm 7.2 is built with plugin support but ships no
 * qemu-plugin.h, so the few API-v1 entry points used here are declared below
 * (signatures as in QEMU 7.2 include/qemu/qemu-plugin.h).
 *
 * Arguments:  b0=ADDR,e0=ADDR[,b1=..,e1=..,b2=..,e2=..],out=FILE
 * Window k opens when a translation block starting at bK is executed and
 * closes when one starting at eK is.  Markers are function entries, hence
 * always block starts; no interrupt is taken inside a window (PRIMASK is set
 * in the UART image, the semihosting image never enables one), so counting
 * whole blocks is exact.  Each closed window appends "k count" to FILE at
 * exit.  Counted: every executed instruction (the begin marker's own body and
 * the call sequence included -- the host subtracts an empty-window
 * calibration).  Not modelled: cycles, pipeline, wait states, caches.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define NW 3
static uint64_t beg[NW], end[NW];
static int active[NW], used[NW];
static uint64_t count[NW];
static char out_path[4096];
static uint64_t *rec;          /* (window, count) pairs */
static size_t nrec, caprec;

typedef struct { uint64_t vaddr; uint64_t n; } tbinfo_t;

static void record(int k, uint64_t c)
{
    if (nrec + 2 > caprec) {
        caprec = caprec ? 2 * caprec : 65536;
        rec = realloc(rec, caprec * sizeof *rec);
        if (!rec) abort();
    }
    rec[nrec++] = (uint64_t)k;
    rec[nrec++] = c;
}

static void tb_exec(unsigned int vcpu, void *ud)
{
    const tbinfo_t *t = ud;
    int k;
    (void)vcpu;
    for (k = 0; k < NW; ++k) {
        if (!used[k]) continue;
        if (t->vaddr == end[k] && active[k]) { active[k] = 0; record(k, count[k]); }
        if (t->vaddr == beg[k]) { active[k] = 1; count[k] = 0; }
        if (active[k]) count[k] += t->n;
    }
}

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    tbinfo_t *t = malloc(sizeof *t);     /* lives as long as the block (never freed: tiny) */
    (void)id;
    if (!t) abort();
    t->vaddr = qemu_plugin_tb_vaddr(tb);
    t->n = qemu_plugin_tb_n_insns(tb);
    qemu_plugin_register_vcpu_tb_exec_cb(tb, tb_exec, QEMU_PLUGIN_CB_NO_REGS, t);
}

static void at_exit(qemu_plugin_id_t id, void *ud)
{
    FILE *f;
    size_t i;
    (void)id; (void)ud;
    if (!out_path[0]) return;
    f = fopen(out_path, "w");
    if (!f) return;
    for (i = 0; i + 1 < nrec; i += 2) fprintf(f, "%u %llu\n", (unsigned)rec[i], (unsigned long long)rec[i + 1]);
    fclose(f);
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    int i;
    (void)info;
    for (i = 0; i < argc; ++i) {
        const char *a = argv[i];
        if (strncmp(a, "out=", 4) == 0) {
            strncpy(out_path, a + 4, sizeof out_path - 1);
        } else if ((a[0] == 'b' || a[0] == 'e') && a[1] >= '0' && a[1] < '0' + NW && a[2] == '=') {
            int k = a[1] - '0';
            uint64_t v = strtoull(a + 3, NULL, 0) & ~1ull;   /* drop the Thumb bit */
            if (a[0] == 'b') beg[k] = v; else end[k] = v;
            used[k] = 1;
        } else {
            fprintf(stderr, "insn_window: unknown argument %s\n", a);
            return -1;
        }
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
