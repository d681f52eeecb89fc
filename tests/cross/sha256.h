/*
 * A small SHA-256 (FIPS 180-4) for the C and C++ conformance harnesses.
 * Header-only, C11 and C++17, no dependencies. Written for dymesh; public
 * domain (or CC0) where that is possible.
 */
#ifndef DYMESH_TEST_SHA256_H
#define DYMESH_TEST_SHA256_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef struct sha256_ctx {
  uint32_t state[8];
  uint8_t block[64];
  size_t used;
  uint64_t length;
} sha256_ctx;

static const uint32_t sha256_k[64] = {
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u, 0x923f82a4u,
    0xab1c5ed5u, 0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u, 0x72be5d74u, 0x80deb1feu,
    0x9bdc06a7u, 0xc19bf174u, 0xe49b69c1u, 0xefbe4786u, 0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu,
    0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau, 0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u,
    0xc6e00bf3u, 0xd5a79147u, 0x06ca6351u, 0x14292967u, 0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu,
    0x53380d13u, 0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u, 0xa2bfe8a1u, 0xa81a664bu,
    0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u, 0x19a4c116u,
    0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au, 0x5b9cca4fu, 0x682e6ff3u,
    0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u, 0x90befffau, 0xa4506cebu, 0xbef9a3f7u,
    0xc67178f2u};

static uint32_t sha256_rotr(uint32_t x, unsigned n) { return (x >> n) | (x << (32u - n)); }

static void sha256_init(sha256_ctx *c) {
  static const uint32_t h0[8] = {0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
                                 0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u};
  memcpy(c->state, h0, sizeof h0);
  c->used = 0;
  c->length = 0;
}

static void sha256_compress(sha256_ctx *c) {
  uint32_t w[64];
  uint32_t h[8];
  int i;
  for (i = 0; i < 16; i++) {
    w[i] = ((uint32_t)c->block[4 * i] << 24) | ((uint32_t)c->block[4 * i + 1] << 16) |
           ((uint32_t)c->block[4 * i + 2] << 8) | (uint32_t)c->block[4 * i + 3];
  }
  for (i = 16; i < 64; i++) {
    uint32_t s0 = sha256_rotr(w[i - 15], 7) ^ sha256_rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    uint32_t s1 = sha256_rotr(w[i - 2], 17) ^ sha256_rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  memcpy(h, c->state, sizeof h);
  for (i = 0; i < 64; i++) {
    uint32_t s1 = sha256_rotr(h[4], 6) ^ sha256_rotr(h[4], 11) ^ sha256_rotr(h[4], 25);
    uint32_t ch = (h[4] & h[5]) ^ (~h[4] & h[6]);
    uint32_t t1 = h[7] + s1 + ch + sha256_k[i] + w[i];
    uint32_t s0 = sha256_rotr(h[0], 2) ^ sha256_rotr(h[0], 13) ^ sha256_rotr(h[0], 22);
    uint32_t maj = (h[0] & h[1]) ^ (h[0] & h[2]) ^ (h[1] & h[2]);
    h[7] = h[6];
    h[6] = h[5];
    h[5] = h[4];
    h[4] = h[3] + t1;
    h[3] = h[2];
    h[2] = h[1];
    h[1] = h[0];
    h[0] = t1 + s0 + maj;
  }
  for (i = 0; i < 8; i++) c->state[i] += h[i];
}

static void sha256_update(sha256_ctx *c, const void *data, size_t len) {
  const uint8_t *p = (const uint8_t *)data;
  c->length += (uint64_t)len;
  while (len > 0) {
    size_t n = 64 - c->used;
    if (n > len) n = len;
    memcpy(c->block + c->used, p, n);
    c->used += n;
    p += n;
    len -= n;
    if (c->used == 64) {
      sha256_compress(c);
      c->used = 0;
    }
  }
}

/* Writes the digest as 64 lower-case hex digits and a NUL into hex[65]. */
static void sha256_finish_hex(sha256_ctx *c, char hex[65]) {
  static const char digits[] = "0123456789abcdef";
  uint64_t bits = c->length * 8u;
  uint8_t pad = 0x80;
  uint8_t len_be[8];
  int i;
  sha256_update(c, &pad, 1);
  pad = 0;
  while (c->used != 56) sha256_update(c, &pad, 1);
  for (i = 0; i < 8; i++) len_be[i] = (uint8_t)(bits >> (56 - 8 * i));
  sha256_update(c, len_be, 8);
  for (i = 0; i < 32; i++) {
    uint8_t b = (uint8_t)(c->state[i / 4] >> (24 - 8 * (i % 4)));
    hex[2 * i] = digits[b >> 4];
    hex[2 * i + 1] = digits[b & 15];
  }
  hex[64] = '\0';
}

/* Adds 32-bit values as little-endian bytes, whatever the host's order. */
static void sha256_update_u32le(sha256_ctx *c, const uint32_t *v, size_t n) {
  size_t i;
  for (i = 0; i < n; i++) {
    uint8_t b[4];
    b[0] = (uint8_t)v[i];
    b[1] = (uint8_t)(v[i] >> 8);
    b[2] = (uint8_t)(v[i] >> 16);
    b[3] = (uint8_t)(v[i] >> 24);
    sha256_update(c, b, 4);
  }
}

#endif /* DYMESH_TEST_SHA256_H */
