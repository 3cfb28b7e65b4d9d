/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "genome_file.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *kind_names[] = {"input", "bias", "hidden", "output"}; /* NodeKind order */
static const char *act_names[] = {"sigmoid", "signed_sigmoid", "linear"}; /* Activation order */

int genome_file_fprint(FILE *f, const Genome *g, const char *origin, Status *st)
{
    fprintf(f, "metamorph-genome %d\n", GENOME_FILE_VERSION);
    fprintf(f, "# format: common/genome_file.h\n");
    fprintf(f, "id %" PRId64 "\ninputs %d\noutputs %d\n", g->id, (int)g->n_inputs,
            (int)g->n_outputs);
    for (int i = 0; i < g->n_nodes; i++) {
        const NodeGene *n = &g->nodes[i];
        fprintf(f, "node %d %s %s\n", (int)n->id, n->kind < 4 ? kind_names[n->kind] : "?",
                n->act < 3 ? act_names[n->act] : "?");
    }
    for (int i = 0; i < g->n_conns; i++) {
        const ConnGene *c = &g->conns[i];
        fprintf(f, "conn %" PRId64 " %d %d %.17g %d\n", c->innov, (int)c->in, (int)c->out,
                c->weight, c->enabled ? 1 : 0);
    }
    fprintf(f, "end\n");
    if (ferror(f))
        return st_fail(st, ST_IO, "%s: write failed: %s", origin, strerror(errno));
    return 0;
}

int genome_file_write(const char *path, const Genome *g, Status *st)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return st_fail(st, ST_IO, "%s: cannot create: %s", path, strerror(errno));
    int rc = genome_file_fprint(f, g, path, st);
    if (fclose(f) != 0 && !rc)
        rc = st_fail(st, ST_IO, "%s: close failed: %s", path, strerror(errno));
    return rc;
}

/* ---- reading ------------------------------------------------------------ */

#define MAX_FIELDS 8

typedef struct Parser {
    const char *origin;
    int line;
    int nf;
    char *f[MAX_FIELDS + 1];
    Status *st;
} Parser;

static int bad(Parser *p, const char *expected, const char *found)
{
    return st_fail(p->st, ST_FORMAT, "%s:%d: expected %s, found %s", p->origin, p->line, expected,
                   found);
}

/* Splits a line (modified in place) into fields; drops a '#' comment. */
static void split(Parser *p, char *s)
{
    char *hash = strchr(s, '#');
    if (hash)
        *hash = '\0';
    p->nf = 0;
    while (*s) {
        while (*s == ' ' || *s == '\t' || *s == '\r')
            s++;
        if (!*s)
            break;
        if (p->nf <= MAX_FIELDS)
            p->f[p->nf] = s;
        p->nf++;
        while (*s && *s != ' ' && *s != '\t' && *s != '\r')
            s++;
        if (*s)
            *s++ = '\0';
    }
}

static int want_fields(Parser *p, int n, const char *what)
{
    if (p->nf == n)
        return 0;
    char found[64];
    snprintf(found, sizeof found, "%d fields", p->nf);
    return bad(p, what, found);
}

static int parse_i64(Parser *p, const char *s, int64_t lo, int64_t hi, const char *what,
                     int64_t *out)
{
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) {
        char exp[160];
        snprintf(exp, sizeof exp, "%s (an integer in %" PRId64 "..%" PRId64 ")", what, lo, hi);
        return bad(p, exp, s);
    }
    *out = v;
    return 0;
}

static int parse_name(Parser *p, const char *s, const char **names, int n, const char *what,
                      int *out)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(s, names[i])) {
            *out = i;
            return 0;
        }
    return bad(p, what, s);
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

static int has_id(const int32_t *sorted, int n, int32_t id)
{
    return bsearch(&id, sorted, (size_t)n, sizeof *sorted, cmp_i32) != NULL;
}

/* The header records, in order: magic, id, inputs, outputs. */
static int parse_header(Parser *p, int k, Genome *g)
{
    int64_t v = 0;
    static const char *keys[] = {"metamorph-genome", "id", "inputs", "outputs"};
    if (p->nf < 1 || strcmp(p->f[0], keys[k])) {
        char exp[64];
        snprintf(exp, sizeof exp, "'%s' record", keys[k]);
        return bad(p, exp, p->nf ? p->f[0] : "an empty line");
    }
    if (want_fields(p, 2, k == 0 ? "'metamorph-genome VERSION'" : "'KEY VALUE'"))
        return ST_FORMAT;
    switch (k) {
    case 0:
        if (parse_i64(p, p->f[1], GENOME_FILE_VERSION, GENOME_FILE_VERSION, "format version", &v))
            return ST_FORMAT;
        break;
    case 1:
        if (parse_i64(p, p->f[1], INT64_MIN, INT64_MAX, "genome id", &v))
            return ST_FORMAT;
        g->id = v;
        break;
    case 2:
    case 3:
        if (parse_i64(p, p->f[1], 1, 100000, k == 2 ? "input count" : "output count", &v))
            return ST_FORMAT;
        if (k == 2)
            g->n_inputs = (int32_t)v;
        else
            g->n_outputs = (int32_t)v;
        break;
    }
    return 0;
}

static int parse_node(Parser *p, Genome *g)
{
    int64_t id = 0;
    int kind = 0, act = 0;
    if (want_fields(p, 4, "'node ID KIND ACT'") ||
        parse_i64(p, p->f[1], 0, INT32_MAX, "node id", &id) ||
        parse_name(p, p->f[2], kind_names, 4, "node kind input|bias|hidden|output", &kind) ||
        parse_name(p, p->f[3], act_names, 3, "activation sigmoid|signed_sigmoid|linear", &act))
        return ST_FORMAT;
    int i = g->n_nodes;
    int want_in = i < g->n_inputs, want_out = !want_in && i < g->n_inputs + g->n_outputs;
    int is_in = kind == NODE_INPUT || kind == NODE_BIAS;
    if (want_in != is_in || want_out != (kind == NODE_OUTPUT)) {
        char exp[96];
        snprintf(exp, sizeof exp, "node %d to be %s", i,
                 want_in ? "an input or bias" : want_out ? "an output" : "hidden");
        return bad(p, exp, p->f[2]);
    }
    if (g->n_nodes >= GENOME_FILE_MAX_NODES)
        return bad(p, "at most GENOME_FILE_MAX_NODES nodes", "more");
    if (genome_add_node(g, (int32_t)id, (NodeKind)kind, (Activation)act) < 0)
        return st_fail(p->st, ST_NOMEM, "%s:%d: out of memory", p->origin, p->line);
    return 0;
}

static int parse_conn(Parser *p, Genome *g, const int32_t *ids, const int32_t *input_ids)
{
    int64_t innov = 0, in = 0, out = 0, en = 0;
    if (want_fields(p, 6, "'conn INNOV IN OUT WEIGHT ENABLED'") ||
        parse_i64(p, p->f[1], 0, INT64_MAX, "innovation number", &innov) ||
        parse_i64(p, p->f[2], 0, INT32_MAX, "source node id", &in) ||
        parse_i64(p, p->f[3], 0, INT32_MAX, "target node id", &out) ||
        parse_i64(p, p->f[5], 0, 1, "enabled flag", &en))
        return ST_FORMAT;
    char *end;
    /* errno is not checked: glibc sets ERANGE for subnormal results,
     * which are valid weights; overflow shows up as !isfinite */
    double w = strtod(p->f[4], &end);
    if (end == p->f[4] || *end || !isfinite(w))
        return bad(p, "a finite weight", p->f[4]);
    if (!has_id(ids, g->n_nodes, (int32_t)in))
        return bad(p, "the source to be a declared node id", p->f[2]);
    if (!has_id(ids, g->n_nodes, (int32_t)out))
        return bad(p, "the target to be a declared node id", p->f[3]);
    if (has_id(input_ids, g->n_inputs, (int32_t)out))
        return bad(p, "a target that is not an input", p->f[3]);
    if (g->n_conns > 0 && innov <= g->conns[g->n_conns - 1].innov)
        return bad(p, "innovations strictly increasing", p->f[1]);
    if (g->n_conns >= GENOME_FILE_MAX_CONNS)
        return bad(p, "at most GENOME_FILE_MAX_CONNS connections", "more");
    if (genome_add_conn(g, innov, (int32_t)in, (int32_t)out, w, (int)en) < 0)
        return st_fail(p->st, ST_NOMEM, "%s:%d: out of memory", p->origin, p->line);
    return 0;
}

/* Sorted copies of all node ids and of the input ids; refuses duplicates. */
static int index_ids(Parser *p, const Genome *g, int32_t **ids, int32_t **input_ids)
{
    *ids = malloc((size_t)g->n_nodes * sizeof **ids);
    *input_ids = malloc((size_t)g->n_inputs * sizeof **input_ids);
    if (!*ids || !*input_ids)
        return st_fail(p->st, ST_NOMEM, "%s: out of memory", p->origin);
    for (int i = 0; i < g->n_nodes; i++)
        (*ids)[i] = g->nodes[i].id;
    for (int i = 0; i < g->n_inputs; i++)
        (*input_ids)[i] = g->nodes[i].id;
    qsort(*ids, (size_t)g->n_nodes, sizeof **ids, cmp_i32);
    qsort(*input_ids, (size_t)g->n_inputs, sizeof **input_ids, cmp_i32);
    for (int i = 1; i < g->n_nodes; i++)
        if ((*ids)[i] == (*ids)[i - 1]) {
            char found[64];
            snprintf(found, sizeof found, "node id %d twice", (int)(*ids)[i]);
            return bad(p, "unique node ids", found);
        }
    return 0;
}

int genome_file_parse(const char *text, const char *origin, Genome *out, Status *st)
{
    genome_free(out);
    char *buf = strdup(text);
    if (!buf)
        return st_fail(st, ST_NOMEM, "%s: out of memory", origin);
    Parser p = {.origin = origin, .line = 0, .st = st};
    Genome g;
    genome_init(&g);
    int32_t *ids = NULL, *input_ids = NULL;
    int header = 0, ended = 0, rc = 0;
    char *save = buf;
    while (!rc && save) {
        char *line = save;
        char *nl = strchr(line, '\n');
        save = nl && nl[1] ? nl + 1 : NULL; /* a final newline ends the last line */
        if (nl)
            *nl = '\0';
        p.line++;
        split(&p, line);
        if (p.nf == 0)
            continue;
        if (ended) {
            rc = bad(&p, "nothing after 'end'", p.f[0]);
        } else if (header < 4) {
            rc = parse_header(&p, header++, &g);
        } else if (!strcmp(p.f[0], "node")) {
            if (ids)
                rc = bad(&p, "all node records before the first conn", "node");
            else
                rc = parse_node(&p, &g);
        } else if (!strcmp(p.f[0], "conn") || !strcmp(p.f[0], "end")) {
            if (!ids && g.n_nodes < g.n_inputs + g.n_outputs) {
                char exp[64], found[64];
                snprintf(exp, sizeof exp, "%d input and output nodes",
                         (int)(g.n_inputs + g.n_outputs));
                snprintf(found, sizeof found, "%d nodes before '%s'", (int)g.n_nodes, p.f[0]);
                rc = bad(&p, exp, found);
            } else if (!ids) {
                rc = index_ids(&p, &g, &ids, &input_ids);
            }
            if (!rc && p.f[0][0] == 'c')
                rc = parse_conn(&p, &g, ids, input_ids);
            else if (!rc) {
                rc = want_fields(&p, 1, "'end' alone");
                ended = !rc;
            }
        } else {
            rc = bad(&p, "a 'node', 'conn' or 'end' record", p.f[0]);
        }
    }
    if (!rc && !ended) {
        rc = st_fail(st, ST_FORMAT, "%s:%d: expected an 'end' record, found the end of the file "
                                    "(truncated?)",
                     origin, p.line);
    }
    /* the line checks above name the line; this one is every reader's */
    if (!rc)
        rc = genome_validate(&g, origin, st);
    free(ids);
    free(input_ids);
    free(buf);
    if (rc) {
        genome_free(&g);
        return rc;
    }
    *out = g;
    return 0;
}

int genome_file_read(const char *path, Genome *out, Status *st)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return st_fail(st, ST_IO, "%s: cannot open: %s", path, strerror(errno));
    size_t cap = 4096, n = 0;
    char *text = malloc(cap);
    int rc = text ? 0 : st_fail(st, ST_NOMEM, "%s: out of memory", path);
    while (!rc) {
        if (n + 1 >= cap) {
            if (cap >= ((size_t)64 << 20)) {
                rc = st_fail(st, ST_FORMAT, "%s: expected a genome file under 64 MiB, found more",
                             path);
                break;
            }
            char *t = realloc(text, cap * 2);
            if (!t) {
                rc = st_fail(st, ST_NOMEM, "%s: out of memory", path);
                break;
            }
            text = t;
            cap *= 2;
        }
        size_t got = fread(text + n, 1, cap - 1 - n, f);
        n += got;
        if (got == 0) {
            if (ferror(f))
                rc = st_fail(st, ST_IO, "%s: read failed: %s", path, strerror(errno));
            break;
        }
    }
    fclose(f);
    if (!rc) {
        text[n] = '\0';
        if (memchr(text, '\0', n))
            rc = st_fail(st, ST_FORMAT, "%s: expected a text file, found a NUL byte", path);
        else
            rc = genome_file_parse(text, path, out, st);
    }
    free(text);
    return rc;
}
