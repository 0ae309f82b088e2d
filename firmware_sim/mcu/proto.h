/*
 * proto.h -- the PIL / port wire protocol (host <-> target), version 2.
 *
 * Framing: every frame is  COBS(raw) 0x00 ; raw is, little-endian,
 *     u8  type      request types 0x01..0x06, 0x08, 0x09 (VSA, vsa_fw.h), 0x0C, 0x0D (relay, relay_fw.h),
 *                   reply = request | 0x80,
 *                   0x7F = error (target -> host)
 *     u8  version   PROTO_VERSION
 *     u16 seq       request: the sequence number the target expects (HELLO: any);
 *                   reply: the request's seq; error: the expected seq
 *     u16 len       payload length in bytes
 *     u8  payload[len]
 *     u32 crc       CRC-32 (IEEE 802.3, reflected 0xEDB88320, init/xorout
 *                   0xFFFFFFFF) over type..payload
 * COBS makes 0x00 a frame delimiter, so a truncated or corrupted frame is
 * always bounded by the next delimiter and the receiver resynchronises there.
 * Payload layouts (all fields explicit, no struct images) are in
 * docs/porting.md and ijc_rt/pil.py.
 */
#ifndef IJC_FW_PROTO_H
#define IJC_FW_PROTO_H
#include <stddef.h>
#include <stdint.h>

#define PROTO_VERSION 3u   /* 2: CONFIG extension block 1 = adaptive loop;
                              3: HELLO carries a u32 host nonce, the 36-byte reply its echo,
                                 the session epoch and the expected sequence number (never
                                 reset by HELLO: replayed frames are refused) */
#define HELLO_REPLY_BYTES 36u
#define PROTO_HDR     6u
#define PROTO_CRC     4u

enum {
    MSG_HELLO = 0x01, MSG_CONFIG = 0x02, MSG_RESET = 0x03, MSG_STEP = 0x04,
    MSG_STATS = 0x05, MSG_EXIT = 0x06, MSG_ERROR = 0x7F, MSG_REPLY = 0x80,
    MSG_VSA_CONFIG = 0x08, MSG_VSA_STEP = 0x09,   /* VSA command blocks (vsa_fw.h) */
    MSG_RELAY_CONFIG = 0x0C, MSG_RELAY_STEP = 0x0D, /* relay autotune blocks (relay_fw.h) */
    MSG_BOOT = 0x87                 /* target -> host once after reset: ready to receive */
};

enum {  /* error frame codes */
    PERR_FRAMING = 1,   /* COBS decoding failed or frame shorter than header + CRC */
    PERR_CRC = 2,       /* CRC mismatch */
    PERR_LENGTH = 3,    /* len field disagrees with the frame size */
    PERR_SEQ = 4,       /* sequence number is not the expected one */
    PERR_TYPE = 5,      /* unknown frame type */
    PERR_VERSION = 6,   /* protocol version mismatch */
    PERR_PAYLOAD = 7,   /* payload size wrong for this type / joint count */
    PERR_STATE = 8,     /* not allowed now (e.g. STEP before every joint is configured) */
    PERR_FIELD = 9,     /* a config field outside its wire range (bool, padding, extension block) */
    PERR_OVERFLOW = 10, /* frame longer than the receive buffer */
    PERR_REPLAY = 11    /* HELLO nonce 0 or equal to the last accepted one (a replay) */
};

#define CFG_WIRE_BYTES 124u   /* see pack_cfg / fw decode_cfg */

uint32_t proto_crc32(const uint8_t *p, size_t n);
size_t   proto_cobs_encode(const uint8_t *in, size_t n, uint8_t *out);
/* returns the decoded size, or (size_t)-1 when the input is not valid COBS */
size_t   proto_cobs_decode(const uint8_t *in, size_t n, uint8_t *out, size_t cap);

static inline uint16_t rd_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t rd_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline float rd_f32(const uint8_t *p)
{
    union { uint32_t u; float f; } v;
    v.u = rd_u32(p);
    return v.f;
}
static inline void wr_u16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static inline void wr_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
static inline void wr_f32(uint8_t *p, float f)
{
    union { uint32_t u; float f; } v;
    v.f = f;
    wr_u32(p, v.u);
}
#endif
