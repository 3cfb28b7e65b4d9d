/* wire.h - flat little-endian byte images of a Genome and of an
 * EvalResult: what travels over MPI (as MPI_BYTE) and into genome files.
 *
 * Genome image, version 1 (all integers little-endian, doubles as their
 * IEEE-754 bits little-endian):
 *   0  "MMGN"             4 bytes magic
 *   4  u16 version = 1, u16 0
 *   8  i64 id
 *  16  i32 n_inputs, i32 n_outputs, i32 n_nodes, i32 n_conns
 *  32  n_nodes x { i32 id, u8 kind, u8 act }                 (6 bytes)
 *      n_conns x { i64 innov, i32 in, i32 out, f64 weight, u8 enabled } (25)
 *      u64 FNV-1a 64 of every byte before it
 * so its size is 40 + 6 n_nodes + 25 n_conns bytes exactly.
 *
 * Decoding refuses (ST_FORMAT, one line, g untouched) anything that is not
 * such an image: short or long buffer, other magic or version, counts that
 * do not fit the buffer or exceed WIRE_MAX_NODES / WIRE_MAX_CONNS, a bad
 * checksum (every single-byte change is caught: FNV-1a's per-byte step is
 * a bijection), node kinds out of place (inputs, then outputs, then
 * hidden), unknown activations, duplicate node ids, links naming missing
 * nodes, innovations not ascending, non-finite weights. It never reads
 * past len and allocates only after the counts are checked against len.
 * Cycles are not a format error (net_build refuses them).
 *
 * EvalResult image, version 1: "MMRS", u16 version, u16 0, then the fields
 * of common/result.h in declaration order (i64, i32, u32, 3 f64, 7 i32,
 * 3 f64), then u64 FNV-1a: WIRE_RESULT_SIZE bytes. */
#ifndef MM_WIRE_H
#define MM_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"

#define WIRE_GENOME_VERSION 1
#define WIRE_RESULT_VERSION 1
#define WIRE_MAX_NODES (1 << 20)
#define WIRE_MAX_CONNS (1 << 22)
#define WIRE_RESULT_SIZE (8 + 8 + 4 + 4 + 3 * 8 + 7 * 4 + 3 * 8 + 8)

/* Bytes of g's image. Cannot fail. */
size_t wire_genome_size(const Genome *g);
/* Writes g's image into buf (cap bytes). Returns 0, or ST_INVALID when
 * cap < wire_genome_size(g) or g's counts are negative or over the limits. */
int wire_genome_encode(const Genome *g, uint8_t *buf, size_t cap, Status *st);
/* Same into a malloc'ed buffer (*buf, *len; caller frees). ST_NOMEM. */
int wire_genome_encode_alloc(const Genome *g, uint8_t **buf, size_t *len, Status *st);
/* Replaces g (an initialised Genome) by the decoded image. On failure g is
 * unchanged. */
int wire_genome_decode(Genome *g, const uint8_t *buf, size_t len, Status *st);

/* Writes r's fixed image. Cannot fail. */
void wire_result_encode(const EvalResult *r, uint8_t buf[WIRE_RESULT_SIZE]);
/* Decodes a result image; ST_FORMAT when len != WIRE_RESULT_SIZE, magic,
 * version or checksum differ. r unchanged on failure. */
int wire_result_decode(EvalResult *r, const uint8_t *buf, size_t len, Status *st);

#endif
