/* SPDX-License-Identifier: GPL-3.0-or-later */
/* args.c - table-driven command-line parsing (args.h). */
#include "common/args.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* "an integer in 1..300" and the like, when the row does not say. */
static void expected_of(const ArgOpt *o, char *buf, size_t n)
{
    if (o->expected) {
        snprintf(buf, n, "%s", o->expected);
        return;
    }
    switch (o->kind) {
    case ARG_INT:
    case ARG_U64: snprintf(buf, n, "an integer in %.0f..%.0f", o->lo, o->hi); break;
    case ARG_DOUBLE:
        snprintf(buf, n, "a number in %s%g, %g]", o->flags & ARG_LO_OPEN ? "(" : "[", o->lo, o->hi);
        break;
    default: snprintf(buf, n, "a value"); break;
    }
}

static int read_value(const ArgOpt *o, const char *v)
{
    char *end = NULL;
    errno = 0;
    switch (o->kind) {
    case ARG_INT: {
        long x = strtol(v, &end, 10);
        if (errno || end == v || *end || (double)x < o->lo || (double)x > o->hi)
            return -1;
        *(int *)o->out = (int)x;
        return 0;
    }
    case ARG_U64: {
        if (*v == '-' || *v == '+')
            return -1;
        unsigned long long x = strtoull(v, &end, 10);
        if (errno || end == v || *end || (double)x < o->lo || (double)x > o->hi)
            return -1;
        *(uint64_t *)o->out = x;
        return 0;
    }
    case ARG_DOUBLE: {
        double x = strtod(v, &end);
        int lo_ok = o->flags & ARG_LO_OPEN ? x > o->lo : x >= o->lo;
        if (end == v || *end || !isfinite(x) || !lo_ok || !(x <= o->hi))
            return -1;
        *(double *)o->out = x;
        return 0;
    }
    case ARG_CHOICE: {
        size_t n = strlen(v);
        for (const char *c = o->expected; c && *c;) {
            const char *bar = strchr(c, '|');
            size_t len = bar ? (size_t)(bar - c) : strlen(c);
            if (len == n && n && strncmp(c, v, n) == 0) {
                *(const char **)o->out = v;
                return 0;
            }
            c = bar ? bar + 1 : c + len;
        }
        return -1;
    }
    default: *(const char **)o->out = v; return 0;
    }
}

int args_parse(const ArgSpec *spec, int argc, char **argv, Status *st)
{
    int n_pos = 0;
    if (spec->n_pos)
        *spec->n_pos = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const ArgOpt *o = NULL;
        for (int k = 0; k < spec->n_opts && !o; k++)
            if (strcmp(a, spec->opts[k].flag) == 0)
                o = &spec->opts[k];
        if (!o && a[0] == '-' && a[1])
            return st_fail(st, ST_USAGE, "%s: unknown argument '%s' (usage: metamorph %s)", spec->cmd,
                           a, spec->usage);
        if (!o) {
            if (n_pos >= spec->max_pos)
                return st_fail(st, ST_USAGE, "%s: unexpected argument %s (usage: metamorph %s)",
                               spec->cmd, a, spec->usage);
            spec->pos[n_pos++] = a;
            if (spec->n_pos)
                *spec->n_pos = n_pos;
            continue;
        }
        if (o->given)
            *o->given = 1;
        if (o->kind == ARG_FLAG) {
            *(int *)o->out = 1;
            continue;
        }
        char exp[160];
        expected_of(o, exp, sizeof exp);
        if (i + 1 >= argc)
            return st_fail(st, ST_USAGE, "%s: %s needs a value (%s)", spec->cmd, a, exp);
        const char *v = argv[++i];
        if (read_value(o, v))
            return st_fail(st, ST_USAGE, "%s: %s %s: expected %s", spec->cmd, a, v, exp);
    }
    return 0;
}

int args_int_list(const char *cmd, const char *flag, const char *v, int lo, int hi, int *out,
                  int max, int *n, Status *st)
{
    *n = 0;
    const char *p = v;
    while (p && *p) {
        char *end = NULL;
        errno = 0;
        long x = strtol(p, &end, 10);
        if (errno || end == p || (*end && *end != ',') || x < lo || x > hi || *n >= max ||
            (*end == ',' && !end[1]))
            break;
        out[(*n)++] = (int)x;
        p = *end ? end + 1 : end;
    }
    if (*n == 0 || (p && *p))
        return st_fail(st, ST_USAGE, "%s: %s %s: expected comma-separated integers in %d..%d (at "
                       "most %d)", cmd, flag, v ? v : "", lo, hi, max);
    return 0;
}
