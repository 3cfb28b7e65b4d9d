/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_load.c - genome + context for `metamorph render` (render_load.h). */
#include "render/render_load.h"

#include <stdlib.h>
#include <string.h>

#include "common/bundle.h"
#include "common/ckpt.h"
#include "common/genome_file.h"
#include "common/record.h"

/* d1, d2, fitness and the stage distances of row k when the group holds
 * them (/champion and /population do, /history/champion does not). */
static void take_scores(const Bundle *b, size_t k, RenderInput *in)
{
    EvalResult r;
    memset(&r, 0, sizeof r);
    size_t n_stages = 0;
    for (int c = 0; c < record_result_n_cols; c++) {
        const RecordCol *col = &record_result_cols[c];
        if (!(col->flags & REC_CHAMPION))
            continue;
        const BundleArray *a = bundle_get(b, col->name, BUNDLE_F64);
        int staged = (col->flags & REC_STAGES) != 0;
        size_t m = a && staged ? a->cols : 1;
        if (!a || (staged ? m < 1 || m > RESULT_MAX_STAGES : a->cols != 0) || (k + 1) * m > a->n)
            return;
        for (size_t j = 0; j < m; j++)
            record_set_f64(col, &r, (int)j, ((const double *)a->data)[k * m + j]);
        if (staged)
            n_stages = m;
    }
    in->have_scores = 1;
    in->d1 = r.d1, in->d2 = r.d2, in->fitness = r.fitness;
    in->n_stages = (int)n_stages;
    memcpy(in->stage_distance, r.stage_distance, sizeof in->stage_distance);
}

int render_load_checkpoint(const char *path, const char *which, RenderInput *in, Status *st)
{
    memset(in, 0, sizeof *in);
    genome_init(&in->genome);
    int64_t want = -1;
    int rc = record_parse_which(which, &want, st);
    if (rc)
        return rc;
    CkptMeta meta;
    memset(&meta, 0, sizeof meta);
    CkptFile *f = ckpt_open(path, &meta, st);
    if (!f)
        return st ? st->code : ST_IO;
    CkptFound found;
    rc = ckpt_find_genome(f, path, want, &in->genome, &found, st);
    if (!rc) {
        take_scores(&found.group, found.row, in);
        snprintf(in->where, sizeof in->where, "/%s", found.where);
    }
    ckpt_found_free(&found);
    if (!rc) {
        /* the resolved config (file + every --set of the run) is what the
           run used; config_text alone misses command-line overrides */
        const char *cfg = meta.config_resolved && meta.config_resolved[0] ? meta.config_resolved
                                                                          : meta.config_text;
        in->config_text = strdup(cfg ? cfg : "");
        snprintf(in->scenario, sizeof in->scenario, "%s", meta.scenario ? meta.scenario : "");
        snprintf(in->stages, sizeof in->stages, "%s", meta.stages ? meta.stages : "");
        in->generation = meta.generation;
        if (!in->config_text)
            rc = st_fail(st, ST_NOMEM, "%s: out of memory", path);
    }
    ckpt_close(f);
    ckpt_meta_free(&meta);
    if (rc)
        render_input_free(in);
    return rc;
}

int render_load_genome_file(const char *path, RenderInput *in, Status *st)
{
    memset(in, 0, sizeof *in);
    genome_init(&in->genome);
    in->generation = -1;
    snprintf(in->where, sizeof in->where, "file");
    int rc = genome_file_read(path, &in->genome, st);
    if (rc)
        render_input_free(in);
    return rc;
}

void render_input_free(RenderInput *in)
{
    if (!in)
        return;
    genome_free(&in->genome);
    free(in->config_text);
    memset(in, 0, sizeof *in);
    genome_init(&in->genome);
}
