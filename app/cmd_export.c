/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_export.c - `metamorph export CHECKPOINT [--genome best|ID] --out
 * FILE.genome`: one genome of a checkpoint as a genome file
 * (common/genome_file.h). best = the best-ever champion (/champion); an ID
 * is looked up in /population, then among the generation champions
 * (/history/champion). An existing --out file is never overwritten. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/app.h"
#include "app/cmd.h"
#include "common/ckpt.h"
#include "common/genome_file.h"
#include "common/record.h"
#include "common/schema.h"

int cmd_export(int argc, char **argv)
{
    const char *ckpt = NULL, *which = "best", *out = NULL;
    const ArgOpt opts[] = {
        {"--genome", ARG_STR, &which, 0, 0, 0, "best or a genome id", NULL},
        {"--out", ARG_STR, &out, 0, 0, 0, "a file name", NULL},
    };
    const ArgSpec spec = {"export", "export CHECKPOINT [--genome best|ID] --out FILE.genome", opts, 2,
                          &ckpt, 1, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    if (!ckpt || !out) {
        fprintf(stderr, "metamorph: export: %s (usage: metamorph %s)\n",
                !ckpt ? "which checkpoint?" : "--out FILE.genome is required", spec.usage);
        return 2;
    }
    int64_t id = -1;
    Status st;
    st_clear(&st);
    if (record_parse_which(which, &id, &st)) {
        fprintf(stderr, "metamorph export: %s\n", st.msg);
        return 2;
    }
    struct stat sb;
    if (stat(out, &sb) == 0) {
        fprintf(stderr, "metamorph export: %s exists; not overwritten\n", out);
        return 2;
    }
    CkptMeta m;
    CkptFile *f = ckpt_open(ckpt, &m, &st);
    if (!f) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return st.code == ST_IO ? 1 : 2;
    }
    Genome g;
    genome_init(&g);
    int code = 0;
    CkptFound found;
    int rc = ckpt_find_genome(f, ckpt, id, &g, &found, &st);
    if (!rc)
        rc = genome_file_write(out, &g, &st);
    if (rc) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        code = rc == ST_IO ? 1 : 2;
    } else {
        printf("%s: genome %lld (%s) written to %s\n", ckpt, (long long)g.id,
               id < 0 ? "best-ever champion"
               : found.prefix[0] ? SCHEMA_GROUP_HISTORY : found.where, out);
    }
    genome_free(&g);
    ckpt_found_free(&found);
    ckpt_close(f);
    ckpt_meta_free(&m);
    return code;
}
