/*
 * dymesh C example: decodes a .dym file and prints its counts, the first
 * triangles and the first vertices of one frame, at full quality and at a
 * coarser level of detail. Build and run (see docs/c-api.md):
 *
 *   cargo build --release -p dymesh-ffi
 *   cc -std=c11 -Wall -Wextra -O2 -Iinclude examples/c/decode.c \
 *      target/release/libdymesh_ffi.a -lpthread -ldl -lm -o decode
 *   ./decode tests/vectors/tube-cube-clusters4.dym 5
 */
#include <stdio.h>
#include <stdlib.h>

#include "dymesh.h"

/* The handle lives in caller memory: a static buffer is enough (it could as
   well be on the stack or from malloc). */
static _Alignas(DYMESH_DECODER_MAX_ALIGN) unsigned char handle_storage[DYMESH_DECODER_MAX_SIZE];

static int report(dymesh_result r, const char *what) {
  char message[128];
  dymesh_error_message(r, message, sizeof message);
  fprintf(stderr, "%s: %s (code %u)\n", what, message, (unsigned)r);
  return 1;
}

static unsigned char *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  unsigned char *bytes = NULL;
  long n;
  if (!f) return NULL;
  if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) > 0 && fseek(f, 0, SEEK_SET) == 0) {
    bytes = malloc((size_t)n);
    if (bytes && fread(bytes, 1, (size_t)n, f) != (size_t)n) {
      free(bytes);
      bytes = NULL;
    }
    *len = (size_t)n;
  }
  fclose(f);
  return bytes;
}

int main(int argc, char **argv) {
  size_t len = 0, v, i;
  unsigned char *file;
  dymesh_info info;
  dymesh_decoder *decoder = NULL;
  dymesh_result r;
  int32_t *work;
  uint32_t *triangles;
  float *positions, *coarse;
  uint32_t frame, basis;

  if (argc < 2) {
    fprintf(stderr, "usage: %s FILE.dym [FRAME]\n", argv[0]);
    return 2;
  }
  file = read_file(argv[1], &len);
  if (!file) {
    fprintf(stderr, "cannot read %s\n", argv[1]);
    return 1;
  }
  printf("dymesh library %s, format %u\n", dymesh_version_string(),
         (unsigned)dymesh_format_version());

  /* 1. The header alone tells the counts and the working memory needed. */
  if ((r = dymesh_info_read(file, len, &info)) != DYMESH_OK) return report(r, "header");
  printf("%u vertices, %u triangles, %u frames, %u clusters, %s vertex order\n",
         (unsigned)info.vertex_count, (unsigned)info.triangle_count,
         (unsigned)info.frame_count, (unsigned)info.cluster_count,
         info.keeps_order ? "input" : "traversal");
  printf("working memory: %llu bytes\n", (unsigned long long)info.work_bytes);

  /* 2. Start the decoder over the file and caller-provided memory. */
  work = malloc((size_t)info.work_bytes);
  v = 3 * (size_t)info.vertex_count;
  triangles = malloc(3 * sizeof *triangles * ((size_t)info.triangle_count + 1));
  positions = malloc(v * sizeof *positions);
  coarse = malloc(v * sizeof *coarse);
  if (!work || !triangles || !positions || !coarse) return 1;
  r = dymesh_decoder_init(handle_storage, sizeof handle_storage, file, len, work,
                          (size_t)info.work_words, &decoder);
  if (r != DYMESH_OK) return report(r, "init");
  for (i = 0; i < info.cluster_count && i < 8; i++) {
    dymesh_decoder_cluster_basis_size(decoder, (uint32_t)i, &basis);
    printf("cluster %u: %u basis vectors\n", (unsigned)i, (unsigned)basis);
  }

  /* 3. Triangles, then any frame on its own. */
  r = dymesh_decoder_triangles(decoder, triangles, 3 * (size_t)info.triangle_count);
  if (r != DYMESH_OK) return report(r, "triangles");
  for (i = 0; i < 3 && i < info.triangle_count; i++) {
    printf("triangle %u: %u %u %u\n", (unsigned)i, (unsigned)triangles[3 * i],
           (unsigned)triangles[3 * i + 1], (unsigned)triangles[3 * i + 2]);
  }
  frame = argc > 2 ? (uint32_t)strtoul(argv[2], NULL, 10) : 0;
  if ((r = dymesh_decoder_frame_f32(decoder, frame, positions, v)) != DYMESH_OK)
    return report(r, "frame");
  /* A coarser level of detail: one component per cluster. */
  if ((r = dymesh_decoder_frame_f32_lod(decoder, frame, 1, coarse, v)) != DYMESH_OK)
    return report(r, "frame (level of detail)");
  printf("frame %u:\n", (unsigned)frame);
  for (i = 0; i < 4 && i < info.vertex_count; i++) {
    printf("  vertex %u: %.6f %.6f %.6f  (1 component: %.6f %.6f %.6f)\n", (unsigned)i,
           positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], coarse[3 * i],
           coarse[3 * i + 1], coarse[3 * i + 2]);
  }

  dymesh_decoder_deinit(decoder);
  free(coarse);
  free(positions);
  free(triangles);
  free(work);
  free(file);
  return 0;
}
