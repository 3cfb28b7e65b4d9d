/* SPDX-License-Identifier: GPL-3.0-or-later */
/* ckpt_genome.c - one genome of a checkpoint, by id or the best-ever
 * (ckpt.h: ckpt_find_genome), for export, render and the benchmarks. */
#include "ckpt.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "record.h"
#include "schema.h"

int record_parse_which(const char *which, int64_t *id, Status *st)
{
    if (strcmp(which, "best") == 0) {
        *id = -1;
        return 0;
    }
    char *end = NULL;
    errno = 0;
    long long v = strtoll(which, &end, 10);
    if (errno || !end || *end || end == which || v < 0)
        return st_fail(st, ST_USAGE, "--genome %s: expected 'best' or a genome id (integer >= 0)",
                       which);
    *id = v;
    return 0;
}

/* Reads group into found and looks for id there (-1: row 0). 0 and
 * found->row, ST_INVALID when absent, or another code. */
static int look_in(CkptFile *f, const char *path, const char *group, const char *prefix,
                   int64_t id, Genome *out, CkptFound *found, Status *st)
{
    bundle_free(&found->group);
    bundle_init(&found->group);
    snprintf(found->where, sizeof found->where, "%s", group);
    found->prefix = prefix;
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, group);
    RecordGenomes t;
    /* the tables inside /history are read with the whole group */
    int in_history = strcmp(group, SCHEMA_GROUP_HISTORY_CHAMPION) == 0 ||
                     strcmp(group, SCHEMA_GROUP_HISTORY_PARETO) == 0;
    int rc = ckpt_read_group(f, in_history ? SCHEMA_GROUP_HISTORY : group, &found->group, st);
    /* /history/pareto is there only with [neat] selection = nsga2 */
    char gid[BUNDLE_NAME_MAX];
    snprintf(gid, sizeof gid, "%s%s", prefix, SCHEMA_GT_GENOME_ID);
    if (!rc && strcmp(group, SCHEMA_GROUP_HISTORY_PARETO) == 0 &&
        !bundle_get(&found->group, gid, BUNDLE_I64))
        return ST_INVALID;
    if (!rc)
        rc = record_genomes_open(&found->group, &record_genome_names_ckpt, prefix, origin, &t, st);
    if (rc)
        return rc;
    long row = id < 0 ? (t.n ? 0 : -1) : record_genomes_find(&t, id);
    if (row < 0)
        return ST_INVALID;
    found->row = (size_t)row;
    return record_genome_get(&t, (size_t)row, out, st);
}

int ckpt_find_genome(CkptFile *f, const char *path, int64_t id, Genome *out, CkptFound *found,
                     Status *st)
{
    memset(found, 0, sizeof *found);
    bundle_init(&found->group);
    int rc;
    if (id < 0) {
        rc = look_in(f, path, SCHEMA_GROUP_CHAMPION, "", -1, out, found, st);
        if (rc == ST_INVALID)
            rc = st_fail(st, ST_FORMAT, "%s: /%s holds no genome", path, SCHEMA_GROUP_CHAMPION);
        return rc;
    }
    rc = look_in(f, path, SCHEMA_GROUP_POPULATION, "", id, out, found, st);
    if (rc == ST_INVALID)
        rc = look_in(f, path, SCHEMA_GROUP_HISTORY_CHAMPION, SCHEMA_HISTORY_CHAMPION_PREFIX, id, out,
                     found, st);
    if (rc == ST_INVALID)
        rc = look_in(f, path, SCHEMA_GROUP_HISTORY_PARETO, SCHEMA_HISTORY_PARETO_PREFIX, id, out, found,
                     st);
    if (rc == ST_INVALID)
        rc = st_fail(st, ST_INVALID, "%s: genome %lld is in neither /%s nor /%s%s", path,
                     (long long)id, SCHEMA_GROUP_POPULATION, SCHEMA_GROUP_HISTORY_CHAMPION,
                     found->group.count && bundle_get(&found->group, SCHEMA_HISTORY_PARETO_PREFIX
                                                      SCHEMA_GT_GENOME_ID, BUNDLE_I64)
                         ? " nor /" SCHEMA_GROUP_HISTORY_PARETO : "");
    return rc;
}

void ckpt_found_free(CkptFound *found)
{
    if (!found)
        return;
    bundle_free(&found->group);
    memset(found, 0, sizeof *found);
}
