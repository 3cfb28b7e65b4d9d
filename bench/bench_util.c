/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "bench_util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "common/ckpt.h"
#include "common/schema.h"

int bench_sim_params(SimParams *out)
{
    AppConfig app;
    Status st;
    if (app_config_load(&app, NULL, &st)) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        app_config_release(&app);
        return app_exit_code(st.code);
    }
    *out = app.sim;
    app_config_release(&app);
    return 0;
}

int bench_best_load(BenchBest *b, const char *path, int want, Status *st)
{
    memset(b, 0, sizeof *b);
    bundle_init(&b->pop);
    CkptMeta meta;
    memset(&meta, 0, sizeof meta);
    CkptFile *f = ckpt_open(path, &meta, st);
    if (!f)
        return st->code;
    int rc = ckpt_read_group(f, SCHEMA_GROUP_POPULATION, &b->pop, st);
    ckpt_close(f);
    char origin[4400];
    if (!rc) {
        snprintf(origin, sizeof origin, "%s (config)", path);
        const char *text = meta.config_resolved && *meta.config_resolved ? meta.config_resolved
                                                                          : meta.config_text;
        rc = app_config_load_text(&b->app, text, origin, st);
    }
    ckpt_meta_free(&meta);
    if (rc)
        return rc;
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_POPULATION);
    if ((rc = record_genomes_open(&b->pop, &record_genome_names_ckpt, "", origin, &b->tab, st)))
        return rc;
    b->n = (int)b->tab.n;
    const BundleArray *fit = bundle_get(&b->pop, SCHEMA_RES_FITNESS, BUNDLE_F64);
    if (!fit || (int)fit->n != b->n)
        return st_fail(st, ST_FORMAT, "%s/fitness missing or not one per genome", origin);
    b->fitness = fit->data;
    b->top = want < b->n ? want : b->n;
    b->order = malloc(sizeof(int) * (size_t)(b->n > 0 ? b->n : 1));
    if (!b->order)
        return st_fail(st, ST_NOMEM, "%s: out of memory", path);
    /* a stable selection of the top fitnesses */
    for (int i = 0; i < b->n; i++)
        b->order[i] = i;
    for (int k = 0; k < b->top; k++) {
        int best = k;
        for (int i = k + 1; i < b->n; i++)
            if (b->fitness[b->order[i]] > b->fitness[b->order[best]])
                best = i;
        int t = b->order[best];
        memmove(b->order + k + 1, b->order + k, sizeof(int) * (size_t)(best - k));
        b->order[k] = t;
    }
    return 0;
}

int bench_best_genome(const BenchBest *b, int k, Genome *g, Status *st)
{
    return record_genome_get(&b->tab, (size_t)b->order[k], g, st);
}

void bench_best_release(BenchBest *b)
{
    free(b->order);
    bundle_free(&b->pop);
    app_config_release(&b->app);
    memset(b, 0, sizeof *b);
}

int bench_best_exit(int code)
{
    return code == ST_FORMAT || code == ST_REFUSED ? 2 : app_exit_code(code);
}

void bench_ellipse_body(int n, double aspect, double *x, double *y)
{
    enum { R = 40, M = (2 * R + 1) * (2 * R + 1) };
    static double cx[M], cy[M], key[M];
    const double a2 = 1.0 / (aspect * aspect);
    int m = 0;
    for (int i = -R; i <= R; i++)
        for (int j = -R; j <= R; j++) {
            cx[m] = j + 0.5 * (i & 1) - 0.25; /* off-centre by a quarter: no symmetric ties */
            cy[m] = i * 0.86602540378443864676 + 0.1;
            key[m] = a2 * cx[m] * cx[m] + cy[m] * cy[m];
            m++;
        }
    for (int k = 0; k < n && k < M; k++) { /* selection of the n smallest keys */
        int best = k;
        for (int q = k + 1; q < m; q++)
            if (key[q] < key[best])
                best = q;
        double t;
        t = key[k], key[k] = key[best], key[best] = t;
        t = cx[k], cx[k] = cx[best], cx[best] = t;
        t = cy[k], cy[k] = cy[best], cy[best] = t;
        x[k] = cx[k];
        y[k] = cy[k];
    }
}
