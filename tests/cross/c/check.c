/*
 * C conformance harness: decodes every vector of tests/vectors through the
 * C ABI (include/dymesh.h and the static library only) and compares the
 * SHA-256 of the file, the triangles and the frames with manifest.txt.
 * Usage: check TARGET_NAME VECTOR_DIR. Prints "TARGET: N vectors bit-exact"
 * or the first difference (exit 1). Built by tests/cross/run.sh with
 * -std=c11 -Wall -Wextra -Wpedantic -Werror -fsanitize=address,undefined.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dymesh.h"
#include "../sha256.h"

static const char *target = "c";

static void fail(const char *what, const char *name, const char *detail) {
  fprintf(stderr, "%s: MISMATCH %s %s: %s\n", target, name, what, detail);
  exit(1);
}

static void check(dymesh_result r, const char *what, const char *name) {
  if (r != DYMESH_OK) {
    char message[128];
    dymesh_error_message(r, message, sizeof message);
    fail(what, name, message);
  }
}

/* The whole file in a buffer of exactly its size, so that the sanitizer
   sees any read past its end. */
static uint8_t *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  uint8_t *bytes;
  long n;
  if (!f) return NULL;
  if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fclose(f);
    return NULL;
  }
  bytes = (uint8_t *)malloc(n > 0 ? (size_t)n : 1);
  if (bytes && fread(bytes, 1, (size_t)n, f) != (size_t)n) {
    free(bytes);
    bytes = NULL;
  }
  fclose(f);
  *len = (size_t)n;
  return bytes;
}

static void hash_values(const void *values, size_t n, char hex[65]) {
  sha256_ctx c;
  uint32_t *v = (uint32_t *)malloc(4 * (n ? n : 1));
  if (!v) exit(2);
  memcpy(v, values, 4 * n); /* int32/float bits as uint32 */
  sha256_init(&c);
  sha256_update_u32le(&c, v, n);
  sha256_finish_hex(&c, hex);
  free(v);
}

int main(int argc, char **argv) {
  char path[4096], line[2600], name[256] = "", hex[65];
  FILE *manifest;
  uint8_t *file = NULL;
  size_t file_len = 0;
  int32_t *work = NULL;
  void *mem = malloc(dymesh_decoder_size());
  dymesh_decoder *decoder = NULL;
  dymesh_info info;
  int32_t *grid = NULL;
  float *positions = NULL;
  uint32_t *triangles = NULL;
  unsigned count = 0;

  if (argc != 3 || !mem) {
    fprintf(stderr, "usage: check TARGET_NAME VECTOR_DIR\n");
    return 2;
  }
  target = argv[1];
  if (dymesh_format_version() != 7) fail("format", "library", "not format 7");
  /* The header's macros are the library's own values. */
  if (dymesh_format_version() != DYMESH_FORMAT_VERSION)
    fail("format", "header", "DYMESH_FORMAT_VERSION differs from the library's");
  if (dymesh_version() !=
      (((uint32_t)DYMESH_VERSION_MAJOR << 16) | ((uint32_t)DYMESH_VERSION_MINOR << 8) |
       (uint32_t)DYMESH_VERSION_PATCH))
    fail("version", "header", "DYMESH_VERSION_* differ from the library's");
  snprintf(path, sizeof path, "%s/manifest.txt", argv[2]);
  manifest = fopen(path, "r");
  if (!manifest) fail("manifest", path, "cannot open");
  while (fgets(line, sizeof line, manifest)) {
    char kind[16], expected[65], file_hash[65];
    unsigned a = 0, b = 0, v, t, f, k, keep;
    line[strcspn(line, "\n")] = '\0';
    if (line[0] == '\0' || line[0] == '#') continue;
    if (sscanf(line, "%15s", kind) != 1) fail("line", "manifest", line);
    if (strcmp(kind, "format") == 0) continue;
    if (strcmp(kind, "vector") == 0) {
      char counts[128], want[128];
      if (sscanf(line, "vector %255s %64s %u %u %u %u %u", name, file_hash, &v, &t, &f, &k,
                 &keep) != 7)
        fail("line", "manifest", line);
      free(file);
      free(work);
      free(grid);
      free(positions);
      free(triangles);
      snprintf(path, sizeof path, "%s/%s", argv[2], name);
      file = read_file(path, &file_len);
      if (!file) fail("file", name, "cannot read");
      {
        sha256_ctx c;
        sha256_init(&c);
        sha256_update(&c, file, file_len);
        sha256_finish_hex(&c, hex);
      }
      if (strcmp(hex, file_hash) != 0) fail("file", name, "bytes differ from the manifest");
      check(dymesh_info_read(file, file_len, &info), "info", name);
      snprintf(counts, sizeof counts, "%u %u %u %u %u", (unsigned)info.vertex_count,
               (unsigned)info.triangle_count, (unsigned)info.frame_count,
               (unsigned)info.cluster_count, (unsigned)info.keeps_order);
      snprintf(want, sizeof want, "%u %u %u %u %u", v, t, f, k, keep);
      if (strcmp(counts, want) != 0) fail("counts", name, counts);
      work = (int32_t *)malloc((size_t)info.work_bytes);
      grid = (int32_t *)malloc(12 * (size_t)info.vertex_count);
      positions = (float *)malloc(12 * (size_t)info.vertex_count);
      triangles = (uint32_t *)malloc(12 * (size_t)info.triangle_count + 4);
      if (!work || !grid || !positions || !triangles) fail("memory", name, "out of memory");
      if (count % 2 == 0) {
        check(dymesh_decoder_init(mem, dymesh_decoder_size(), file, file_len, work,
                                  (size_t)info.work_words, &decoder),
              "init", name);
      } else {
        /* Every other vector through progressive decoding: opened on a copy
           of the bytes it needs (header, global chunks, segment table), a
           frame not arrived refused, then fed the whole file from its own
           buffer (the bytes moved). */
        size_t need = 0, len;
        uint8_t *prefix;
        dymesh_arrival arrival;
        do {
          len = need;
          check(dymesh_bytes_to_open(file, len, &need), "bytes to open", name);
          if (need > file_len) fail("bytes to open", name, "past the file");
        } while (need > len);
        prefix = (uint8_t *)malloc(len);
        if (!prefix) fail("memory", name, "out of memory");
        memcpy(prefix, file, len);
        check(dymesh_decoder_init_prefix(mem, dymesh_decoder_size(), prefix, len, work,
                                         (size_t)info.work_words, &decoder),
              "init prefix", name);
        check(dymesh_decoder_arrival(decoder, &arrival), "arrival", name);
        if (arrival.frames != 0 || arrival.complete)
          fail("arrival", name, "frames before the first segment");
        if (dymesh_decoder_frame(decoder, 0, grid, 3 * (size_t)info.vertex_count) !=
            DYMESH_SEGMENT_NOT_ARRIVED)
          fail("progressive", name, "frame 0 decoded before its segment arrived");
        if (dymesh_decoder_finish(decoder) != DYMESH_TRUNCATED)
          fail("progressive", name, "a short stream finished");
        check(dymesh_decoder_feed(decoder, file, file_len, &arrival), "feed", name);
        free(prefix);
        if (!arrival.complete || arrival.frames != info.frame_count)
          fail("arrival", name, "the whole file is not complete");
        check(dymesh_decoder_finish(decoder), "finish", name);
      }
      count++;
      continue;
    }
    if (!decoder) fail("line", "manifest", line);
    if (strcmp(kind, "mesh") == 0 || strcmp(kind, "time") == 0 || strcmp(kind, "group") == 0) {
      /* Header counts, the time base, a group: compared as text. */
      char got[600], want[600];
      snprintf(want, sizeof want, "%s", line + strlen(kind) + 1);
      if (strcmp(kind, "mesh") == 0) {
        snprintf(got, sizeof got, "%u %u %u %u", (unsigned)info.coded_vertex_count,
                 (unsigned)info.geometry_vertex_count, (unsigned)info.side_triangle_count,
                 (unsigned)info.group_count);
      } else if (strcmp(kind, "time") == 0) {
        uint64_t bits;
        memcpy(&bits, &info.start_time, sizeof bits);
        if (info.has_time)
          snprintf(got, sizeof got, "%u %u %016llx", (unsigned)info.frame_rate_numerator,
                   (unsigned)info.frame_rate_denominator, (unsigned long long)bits);
        else
          snprintf(got, sizeof got, "none");
      } else {
        dymesh_group g;
        size_t k, at;
        if (sscanf(line, "group %u", &a) != 1) fail("line", "manifest", line);
        check(dymesh_decoder_group(decoder, a, &g), "group", name);
        at = (size_t)snprintf(got, sizeof got, "%u %u %u %u %u ", a, (unsigned)g.first_vertex,
                              (unsigned)(g.first_vertex + g.vertex_count),
                              (unsigned)g.first_triangle,
                              (unsigned)(g.first_triangle + g.triangle_count));
        if (g.name_len == 0) snprintf(got + at, sizeof got - at, "-");
        for (k = 0; k < g.name_len && at + 3 < sizeof got; k++, at += 2)
          snprintf(got + at, sizeof got - at, "%02x", (unsigned)(unsigned char)g.name[k]);
      }
      if (strcmp(got, want) != 0) {
        char detail[1300];
        snprintf(detail, sizeof detail, "expected %s, decoded %s", want, got);
        fail(kind, name, detail);
      }
      continue;
    }
    if (strcmp(kind, "triangles") == 0 && sscanf(line, "triangles %64s", expected) == 1) {
      check(dymesh_decoder_triangles(decoder, triangles, 3 * (size_t)info.triangle_count),
            "triangles", name);
      hash_values(triangles, 3 * (size_t)info.triangle_count, hex);
    } else if (strcmp(kind, "frame") == 0 && sscanf(line, "frame %u %64s", &a, expected) == 2) {
      check(dymesh_decoder_seek(decoder, a), "seek", name);
      check(dymesh_decoder_frame(decoder, a, grid, 3 * (size_t)info.vertex_count), "frame",
            name);
      hash_values(grid, 3 * (size_t)info.vertex_count, hex);
    } else if (strcmp(kind, "lod") == 0 && sscanf(line, "lod %u %u %64s", &b, &a, expected) == 3) {
      check(dymesh_decoder_seek(decoder, a), "seek", name);
      check(dymesh_decoder_frame_lod(decoder, a, b, grid, 3 * (size_t)info.vertex_count), "lod",
            name);
      hash_values(grid, 3 * (size_t)info.vertex_count, hex);
    } else if (strcmp(kind, "f32") == 0 && sscanf(line, "f32 %u %64s", &a, expected) == 2) {
      check(dymesh_decoder_seek(decoder, a), "seek", name);
      check(dymesh_decoder_frame_f32(decoder, a, positions, 3 * (size_t)info.vertex_count),
            "f32", name);
      hash_values(positions, 3 * (size_t)info.vertex_count, hex);
    } else {
      fail("line", "manifest", line);
    }
    if (strcmp(hex, expected) != 0) {
      char detail[160];
      *strrchr(line, ' ') = '\0'; /* "frame 3 HASH" -> "frame 3" */
      snprintf(detail, sizeof detail, "expected %s, decoded %s", expected, hex);
      fail(line, name, detail);
    }
  }
  fclose(manifest);
  if (decoder) check(dymesh_decoder_deinit(decoder), "deinit", name);
  free(file);
  free(work);
  free(grid);
  free(positions);
  free(triangles);
  free(mem);
  if (count == 0) fail("manifest", "manifest", "no vectors");
  printf("%s: %u vectors bit-exact\n", target, count);
  return 0;
}
