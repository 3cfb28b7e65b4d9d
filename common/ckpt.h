/* SPDX-License-Identifier: GPL-3.0-or-later */
/* ckpt.h - HDF5 checkpoint files (docs/evolve.md has the
 * layout).
 *
 * A checkpoint is one HDF5 file (serial HDF5, master only) holding root
 * attributes (CkptMeta) and groups of 1-D datasets, each group given as a
 * Bundle (common/bundle.h; a name "a/b" makes subgroup a). Object
 * timestamps are off on the file, every group and every dataset, and the
 * layout depends only on the data, so equal data give byte-identical files
 * (`cmp`). Arrays of 256 elements or more are chunked with shuffle +
 * deflate.
 *
 * Seal: the first 512 bytes of the file are an HDF5 user block (HDF5
 * tools and h5py skip it) holding "metamorph-seal 1", the file size and an
 * FNV-1a 64 of every byte after the user block. Readers check it first,
 * so a truncated file or a flipped byte anywhere is refused before HDF5
 * sees it.
 *
 * Atomic update (ckpt_write): the file is built in memory (HDF5's core
 * driver: HDF5 never writes to disk itself), sealed, written to
 * DIR/checkpoint.h5.tmp and fsynced; the current DIR/checkpoint.h5 (if
 * any) becomes DIR/checkpoint.prev.h5 (a hard link, so a valid
 * checkpoint.h5 exists at every instant), the temporary file is renamed
 * over checkpoint.h5, and the folder is fsynced. Any failure (a full
 * disk: "PATH: cannot write: No space left on device") removes the
 * temporary files and leaves checkpoint.h5 as it was, and
 * checkpoint.prev.h5 too (unless the very last rename fails: then .prev
 * is already a link to checkpoint.h5); the process can go on using HDF5
 * and exit normally.
 *
 * Failure contract: 0 or a StatusCode with one line naming the file (and
 * dataset or attribute): ST_IO (cannot open/write/sync/rename), ST_FORMAT
 * (truncated, corrupt, unreadable dataset), ST_REFUSED (an intact HDF5
 * file of another format or version), ST_NOMEM. HDF5's own error stack is
 * never printed. Not collective (the master alone calls it). */
#ifndef MM_CKPT_H
#define MM_CKPT_H

#include <stdint.h>

#include "bundle.h"
#include "genome.h"
#include "status.h"

#define CKPT_FORMAT "metamorph-checkpoint"
#define CKPT_FORMAT_VERSION 3 /* 2: /history has the step guard's columns; 3: per-stage
                                 results (stage_* datasets, the stages attribute) */
#define CKPT_FILE "checkpoint.h5"
#define CKPT_PREV_FILE "checkpoint.prev.h5"
#define CKPT_TMP_FILE "checkpoint.h5.tmp"

/* Root attributes. Strings are owned by the struct after ckpt_open
 * (ckpt_meta_free releases them); for ckpt_write they are borrowed. */
typedef struct CkptMeta {
    char *format;          /* "metamorph-checkpoint" */
    int64_t format_version;
    char *config_hash;     /* hex of cfg_identity_hash */
    char *config_text;     /* the config file's text ("" for defaults) */
    char *config_resolved; /* cfg_dump_string(set, identity_only = 1) */
    char *git_rev;
    int64_t generation;    /* generations completed */
    char *scenario;
    char *stages;          /* the life cycle, "water:600, land:600" */
} CkptMeta;

/* One group of the file: every array of b becomes path/name. */
typedef struct CkptGroup {
    const char *path; /* "neat", "history", ... */
    const Bundle *b;
} CkptGroup;

/* Writes a sealed checkpoint file at path (format and format_version in
 * meta are ignored: the constants above are written). Overwrites path. */
int ckpt_write_file(const char *path, const CkptMeta *meta, const CkptGroup *groups, int n_groups,
                    Status *st);

/* Atomic update of DIR/checkpoint.h5 as described above. */
int ckpt_write(const char *dir, const CkptMeta *meta, const CkptGroup *groups, int n_groups,
               Status *st);

/* Checks the seal only (ST_FORMAT for truncated / corrupt / unsealed
 * files with the reason). */
int ckpt_verify(const char *path, Status *st);

typedef struct CkptFile CkptFile;

/* Verifies the seal, opens the file, checks format and version, and reads
 * the root attributes into *meta (ckpt_meta_free it). NULL on failure.
 * An unsealed HDF5 file is reported as another format (ST_REFUSED). */
CkptFile *ckpt_open(const char *path, CkptMeta *meta, Status *st);
/* Reads every dataset under group (recursively; names relative to the
 * group, "champion/node_id") into out, which must be empty. A missing
 * group is ST_FORMAT. */
int ckpt_read_group(CkptFile *f, const char *group, Bundle *out, Status *st);
/* Accepts NULL. */
void ckpt_close(CkptFile *f);
/* Frees the strings ckpt_open allocated and zeroes m. Accepts NULL. */
void ckpt_meta_free(CkptMeta *m);

/* Genomes, results and history rows as datasets: common/record.h; every
 * name: common/schema.h. */

/* Where ckpt_find_genome found a genome: its group (read whole, owned:
 * ckpt_found_free), the group's name ("champion", "population",
 * "history/champion", "history/pareto") and the genome's row in its
 * tables. */
typedef struct CkptFound {
    Bundle group;
    char where[32];
    const char *prefix; /* of the tables in group: "", "champion/" or "pareto/" */
    size_t row;
} CkptFound;

/* Genome id (-1: the best-ever champion, /champion) of the checkpoint f
 * (opened from path): searched in /population, then among the generation
 * champions (/history/champion), then on nsga2's Pareto front
 * (/history/pareto, when the run has one). Fills out (validated) and
 * found. 0, ST_INVALID "PATH: genome ID is in neither /population nor
 * /history/champion[ nor /history/pareto]", or a read / table error. */
int ckpt_find_genome(CkptFile *f, const char *path, int64_t id, Genome *out, CkptFound *found,
                     Status *st);
/* Accepts NULL. */
void ckpt_found_free(CkptFound *found);

#endif
