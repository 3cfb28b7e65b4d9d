/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_inspect.c - `metamorph inspect FILE.h5`: what a checkpoint holds
 * (format, generation, config hash, life cycle, best fitness and the
 * champion's distance per stage, the last generation's best per stage,
 * population size, history length, the step guard), after checking its
 * seal. Exit 0, 2 for a file that is not an intact checkpoint, 1 when it
 * cannot be read. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "app/app.h"
#include "app/cmd.h"
#include "common/ckpt.h"
#include "common/record.h"
#include "common/schema.h"

static int inspect_exit(int code) { return code == ST_IO || code == ST_NOMEM ? 1 : 2; }

/* The step guard's columns: the last generation's relative changes and
 * the largest over the run, per stage ("off" when the run had it off). */
static void print_step_guard(const Bundle *hist)
{
    const char *names[2] = {"champion_step_error_d1", "champion_step_error_d2"};
    for (int k = 0; k < 2; k++) {
        const BundleArray *a = bundle_get(hist, names[k], BUNDLE_F64);
        const double *v = a ? a->data : NULL;
        size_t n = a ? a->n : 0, on = 0;
        double worst = 0.0;
        for (size_t i = 0; i < n; i++)
            if (!isnan(v[i])) {
                on++;
                worst = fabs(v[i]) > fabs(worst) ? v[i] : worst;
            }
        if (!on)
            printf("step error d%d    off (no [run] step_guard in this run)\n", k + 1);
        else
            printf("step error d%d    %+.3f at the last generation, largest %+.3f (champion at a quarter "
                   "of the step)\n", k + 1, isnan(v[n - 1]) ? 0.0 : v[n - 1], worst);
    }
}

/* Row `row` of a 2-D dataset (rows x stages), or NULL when it has no
 * such row; *n its stages. */
static const void *stage_row(const Bundle *b, const char *name, BundleType t, size_t row, size_t *n)
{
    const BundleArray *a = bundle_get(b, name, t);
    if (!a || !a->cols || (row + 1) * a->cols > a->n)
        return NULL;
    *n = a->cols;
    return (const char *)a->data + row * a->cols * bundle_elem_size(t);
}

/* The life cycle and, per stage, the champion's distance and the last
 * generation's best genome's cells (added, removed) and step error. */
static void print_stages(const char *stages, const Bundle *champ, const Bundle *hist, size_t n_hist)
{
    printf("stages           %s\n", stages);
    EvalStageSpec spec[EVAL_MAX_STAGES];
    int ns = 0;
    char why[256];
    if (eval_stages_parse(stages, spec, &ns, why, sizeof why))
        ns = 0;
    size_t n = 0, nc = 0, na = 0, nr = 0, ne = 0;
    const double *d = stage_row(champ, "stage_distance", BUNDLE_F64, 0, &n);
    size_t last = n_hist ? n_hist - 1 : 0;
    const int64_t *c = n_hist ? stage_row(hist, "best_stage_cells", BUNDLE_I64, last, &nc) : NULL;
    const int64_t *ad = n_hist ? stage_row(hist, "best_stage_added", BUNDLE_I64, last, &na) : NULL;
    const int64_t *rm = n_hist ? stage_row(hist, "best_stage_removed", BUNDLE_I64, last, &nr) : NULL;
    const double *e = n_hist ? stage_row(hist, "champion_step_error_stage", BUNDLE_F64, last, &ne) : NULL;
    for (size_t k = 0; d && k < n; k++) {
        printf("stage %zu %-7s  champion distance %.6g", k + 1,
               (int)k < ns ? eval_stage_scene_name(spec[k].scene) : "?", d[k]);
        if (c && k < nc && ad && k < na && rm && k < nr)
            printf("; last generation's best: %lld cells (+%lld, -%lld)", (long long)c[k],
                   (long long)ad[k], (long long)rm[k]);
        if (e && k < ne && !isnan(e[k]))
            printf(", step error %+.3f", e[k]);
        putchar('\n');
    }
}

int cmd_inspect(int argc, char **argv)
{
    const char *path = NULL;
    const ArgSpec spec = {"inspect", "inspect FILE.h5", NULL, 0, &path, 1, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    if (!path) {
        fprintf(stderr, "metamorph: inspect: which file? (usage: metamorph inspect FILE.h5)\n");
        return 2;
    }
    Status st;
    st_clear(&st);
    CkptMeta m;
    CkptFile *f = ckpt_open(path, &m, &st);
    if (!f) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return inspect_exit(st.code);
    }
    Bundle pop, champ, hist;
    bundle_init(&pop);
    bundle_init(&champ);
    bundle_init(&hist);
    int rc = ckpt_read_group(f, SCHEMA_GROUP_POPULATION, &pop, &st);
    if (!rc)
        rc = ckpt_read_group(f, SCHEMA_GROUP_CHAMPION, &champ, &st);
    if (!rc)
        rc = ckpt_read_group(f, SCHEMA_GROUP_HISTORY, &hist, &st);
    const BundleArray *fit = rc ? NULL : bundle_get(&champ, SCHEMA_RES_FITNESS, BUNDLE_F64);
    const BundleArray *hg = rc ? NULL : bundle_get(&hist, SCHEMA_HIST_GENERATION, BUNDLE_I64);
    RecordGenomes tab;
    int n_pop = -1;
    if (!rc) {
        char origin[4400];
        snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_POPULATION);
        n_pop = record_genomes_open(&pop, &record_genome_names_ckpt, "", origin, &tab, &st) ? -1
                                                                                          : (int)tab.n;
    }
    if (!rc && (!fit || fit->n != 1 || !hg || n_pop < 0))
        rc = st.code ? st.code : st_fail(&st, ST_FORMAT, "%s: /champion/fitness or /history/generation "
                                         "missing", path);
    if (rc) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
    } else {
        const double *pf = bundle_get(&pop, SCHEMA_RES_FITNESS, BUNDLE_F64)
                               ? bundle_get(&pop, SCHEMA_RES_FITNESS, BUNDLE_F64)->data
                               : NULL;
        double best_now = 0;
        for (int i = 0; pf && i < n_pop; i++)
            if (pf[i] > best_now)
                best_now = pf[i];
        printf("file             %s\n", path);
        printf("format           %s %lld\n", m.format, (long long)m.format_version);
        printf("generations      %lld (0..%lld done)\n", (long long)m.generation, (long long)m.generation - 1);
        printf("config hash      %s\n", m.config_hash);
        printf("scenario         %s\n", m.scenario);
        printf("git revision     %s\n", m.git_rev);
        printf("best fitness     %.17g\n", *(const double *)fit->data);
        printf("best last gen    %.17g\n", best_now);
        printf("population size  %d\n", n_pop);
        printf("history length   %zu\n", hg->n);
        print_stages(m.stages, &champ, &hist, hg->n);
        print_step_guard(&hist);
    }
    bundle_free(&pop);
    bundle_free(&champ);
    bundle_free(&hist);
    ckpt_close(f);
    ckpt_meta_free(&m);
    return rc ? inspect_exit(rc) : 0;
}
