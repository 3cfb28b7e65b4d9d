/* SPDX-License-Identifier: GPL-3.0-or-later */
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
 * a bijection), then whatever genome_validate (common/genome.h) refuses,
 * as every other reader of a genome does: nodes out of place, unknown
 * activations, duplicate ids, links naming missing nodes or ending in an
 * input, innovations not ascending, non-finite weights, cycles. It never
 * reads past len and allocates only after the counts are checked against
 * len.
 *
 * EvalResult image, version 4 (3: the per-stage fields; 4: their dx, dy): "MMRS", u16
 * version, u16 0, then the fields of common/result.h in the order of
 * record_result_cols (common/record.h: a field added there travels
 * without another edit), 4 or 8 bytes each (doubles as their bits; a
 * per-stage column all RESULT_MAX_STAGES of its fields), then u64 FNV-1a:
 * wire_result_size() bytes, at most WIRE_RESULT_MAX. */
#ifndef MM_WIRE_H
#define MM_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"

#define WIRE_GENOME_VERSION 1
#define WIRE_RESULT_VERSION 4
#define WIRE_MAX_NODES GENOME_MAX_NODES
#define WIRE_MAX_CONNS GENOME_MAX_CONNS
/* Room for any result image: each field takes its C size, the frame 16. */
#define WIRE_RESULT_MAX (16 + sizeof(EvalResult))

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

/* Bytes of a result image. Cannot fail. */
size_t wire_result_size(void);
/* Writes r's image (wire_result_size() bytes). Cannot fail. */
void wire_result_encode(const EvalResult *r, uint8_t buf[WIRE_RESULT_MAX]);
/* Decodes a result image; ST_FORMAT when len != wire_result_size(), magic,
 * version or checksum differ. r unchanged on failure. */
int wire_result_decode(EvalResult *r, const uint8_t *buf, size_t len, Status *st);

#endif
