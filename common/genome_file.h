/* SPDX-License-Identifier: GPL-3.0-or-later */
/* genome_file.h - one genome as a small text file (`metamorph eval
 * --genome FILE` reads it; `evolve` and `export` write it).
 *
 * Format (version 1), one record per line, '#' starts a comment, blank
 * lines ignored, fields separated by spaces or tabs:
 *
 *   metamorph-genome 1                  first record: magic and version
 *   id 42                               genome id (int64)
 *   inputs 6                            number of input nodes (>= 1)
 *   outputs 7                           number of output nodes (>= 1)
 *   node ID KIND ACT                    one per node gene, in genome order:
 *                                       the inputs, then the outputs, then
 *                                       hidden nodes; KIND = input | bias |
 *                                       output | hidden; ACT = sigmoid |
 *                                       signed_sigmoid | linear
 *   conn INNOV IN OUT WEIGHT ENABLED    one per connection gene, innovation
 *                                       strictly increasing; WEIGHT finite
 *                                       (written %.17g, so it reads back
 *                                       bit-identical); ENABLED 0 or 1
 *   end                                 last record (a file without it is
 *                                       taken as truncated)
 *
 * Checks on reading (each failure is one line "FILE:LINE: expected ...,
 * found ..."): magic and version; every record's field count and types;
 * node ids unique, kinds in the order above and matching the input/output
 * counts; connections naming existing nodes, not ending in an input,
 * innovations increasing; at most GENOME_FILE_MAX_NODES nodes and
 * GENOME_FILE_MAX_CONNS connections; then genome_validate (common/genome.h),
 * the check every reader of a genome makes (a cycle over enabled
 * connections is refused there). */
#ifndef MM_GENOME_FILE_H
#define MM_GENOME_FILE_H

#include <stdio.h>

#include "common/genome.h"
#include "common/status.h"

#define GENOME_FILE_VERSION 1
#define GENOME_FILE_MAX_NODES GENOME_MAX_NODES
#define GENOME_FILE_MAX_CONNS GENOME_MAX_CONNS

/* Writes g in the format above to f. Returns 0, or ST_IO when a write
 * fails (st names `origin`). */
int genome_file_fprint(FILE *f, const Genome *g, const char *origin, Status *st);
/* Writes g to path (created or truncated; flushed and closed). Returns 0
 * or ST_IO with one line. */
int genome_file_write(const char *path, const Genome *g, Status *st);
/* Parses text (NUL-terminated); origin names it in messages. On success
 * out holds the genome (its old arrays are freed first); on failure out is
 * left empty and ST_FORMAT (or ST_NOMEM) returned with one line. */
int genome_file_parse(const char *text, const char *origin, Genome *out, Status *st);
/* Reads and parses the file at path: ST_IO when it cannot be read, else as
 * genome_file_parse. */
int genome_file_read(const char *path, Genome *out, Status *st);

#endif
