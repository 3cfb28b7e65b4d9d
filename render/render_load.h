/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_load.h - the genome `metamorph render` draws, with the context it
 * was evaluated in: from a checkpoint (the best-ever champion, or a genome
 * id searched in /population and then /history/champion) or from a genome
 * text file (common/genome_file.h).
 *
 * Genomes come from the checkpoint's tables through common/record
 * (ckpt_find_genome), so every one passes genome_validate, as export's
 * and resume's do.
 *
 * Failure contract: 0, or ST_IO / ST_FORMAT / ST_REFUSED (from
 * common/ckpt), ST_FORMAT (a table that does not fit the schema),
 * ST_INVALID (the genome id is in neither table), ST_NOMEM, with one line
 * naming the file and dataset. On failure *in is left empty. */
#ifndef MM_RENDER_LOAD_H
#define MM_RENDER_LOAD_H

#include <stdint.h>

#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"

typedef struct RenderInput {
    Genome genome;
    char *config_text;  /* owned; the checkpoint's resolved config (config_resolved: the
                           file plus the run's --set overrides), or its config_text when
                           that is empty; NULL for a genome file */
    char scenario[32];  /* "water2land" / "land2water" / "stages"; "" when unknown */
    char stages[256];   /* the life cycle, "water:600, land:600"; "" when unknown */
    int have_scores;    /* 1 when d1, d2, fitness and the stage distances came from the file */
    double d1, d2, fitness;
    int n_stages;       /* stage distances held (0: none) */
    double stage_distance[RESULT_MAX_STAGES];
    int64_t generation; /* the checkpoint's completed generations, -1 for a file */
    char where[64];     /* "/champion", "/population", "/history/champion", "file" */
} RenderInput;

/* which: "best" (the /champion group) or a decimal genome id. */
int render_load_checkpoint(const char *path, const char *which, RenderInput *in, Status *st);
int render_load_genome_file(const char *path, RenderInput *in, Status *st);
/* Releases the genome and text and zeroes in. Accepts NULL. */
void render_input_free(RenderInput *in);

#endif
