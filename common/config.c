/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* Position of a key inside the set's flat "seen" array. */
static int key_slot(const CfgSet *set, int sec, int key)
{
    int slot = 0;
    for (int s = 0; s < sec; s++)
        slot += set->sections[s].n_keys;
    return slot + key;
}

static int total_keys(const CfgSet *set)
{
    int n = 0;
    for (int s = 0; s < set->n_sections; s++)
        n += set->sections[s].n_keys;
    return n;
}

static int find_section(const CfgSet *set, const char *name)
{
    for (int s = 0; s < set->n_sections; s++)
        if (strcmp(set->sections[s].name, name) == 0)
            return s;
    return -1;
}

static int find_key(const CfgSection *sec, const char *name)
{
    for (int k = 0; k < sec->n_keys; k++)
        if (strcmp(sec->keys[k].key, name) == 0)
            return k;
    return -1;
}

/* Levenshtein distance, for "did you mean" (names are short). */
static int edit_distance(const char *a, const char *b)
{
    int la = (int)strlen(a), lb = (int)strlen(b);
    if (la > 63 || lb > 63)
        return 99;
    int d[64][64];
    for (int i = 0; i <= la; i++)
        d[i][0] = i;
    for (int j = 0; j <= lb; j++)
        d[0][j] = j;
    for (int i = 1; i <= la; i++)
        for (int j = 1; j <= lb; j++) {
            int sub = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            int del = d[i - 1][j] + 1, ins = d[i][j - 1] + 1;
            d[i][j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
        }
    return d[la][lb];
}

/* Writes " (did you mean X?)" into buf when some candidate is close. */
static void suggest(char *buf, size_t n, const char *word, const char *const *cands, int nc)
{
    int best = -1, bestd = 99;
    for (int i = 0; i < nc; i++) {
        int d = edit_distance(word, cands[i]);
        if (d < bestd) {
            bestd = d;
            best = i;
        }
    }
    int limit = (int)strlen(word) / 3 + 1;
    if (best >= 0 && bestd <= limit)
        snprintf(buf, n, " (did you mean %s?)", cands[best]);
    else
        buf[0] = '\0';
}

static void *field(const CfgSection *sec, const CfgKey *k)
{
    return (char *)sec->base + k->offset;
}

static int parse_bool(const char *v, int *out)
{
    static const char *yes[] = {"1", "true", "yes", "on"};
    static const char *no[] = {"0", "false", "no", "off"};
    for (int i = 0; i < 4; i++) {
        if (strcasecmp(v, yes[i]) == 0) {
            *out = 1;
            return 0;
        }
        if (strcasecmp(v, no[i]) == 0) {
            *out = 0;
            return 0;
        }
    }
    return -1;
}

static int parse_enum(const char *choices, const char *v, int *out)
{
    int idx = 0;
    const char *p = choices;
    size_t lv = strlen(v);
    while (*p) {
        const char *bar = strchr(p, '|');
        size_t len = bar ? (size_t)(bar - p) : strlen(p);
        if (len == lv && strncmp(p, v, len) == 0) {
            *out = idx;
            return 0;
        }
        idx++;
        if (!bar)
            break;
        p = bar + 1;
    }
    return -1;
}

/* The n-th choice of an enum into buf. */
static void enum_name(const char *choices, int n, char *buf, size_t size)
{
    const char *p = choices;
    for (int i = 0; i < n && p; i++) {
        p = strchr(p, '|');
        if (p)
            p++;
    }
    if (!p) {
        snprintf(buf, size, "?");
        return;
    }
    const char *bar = strchr(p, '|');
    size_t len = bar ? (size_t)(bar - p) : strlen(p);
    if (len >= size)
        len = size - 1;
    memcpy(buf, p, len);
    buf[len] = '\0';
}

static const char *type_name(CfgType t)
{
    switch (t) {
    case CFG_INT: return "int";
    case CFG_U64: return "uint64";
    case CFG_DOUBLE: return "double";
    case CFG_BOOL: return "bool";
    case CFG_ENUM: return "enum";
    case CFG_STRING: return "string";
    }
    return "?";
}

/* Formats a double so it parses back to the same bits. */
static void fmt_double(char *buf, size_t n, double x)
{
    for (int prec = 6; prec <= 17; prec++) {
        snprintf(buf, n, "%.*g", prec, x);
        if (strtod(buf, NULL) == x)
            return;
    }
}

static void fmt_bound(char *buf, size_t n, double x)
{
    if (isinf(x))
        snprintf(buf, n, "%s", x > 0 ? "inf" : "-inf");
    else
        fmt_double(buf, n, x);
}

/* Parses value v into key k's field. On failure writes the reason into
 * why (e.g. "expected an integer, found 'x'") and returns -1. */
static int set_value(const CfgSection *sec, const CfgKey *k, const char *v, char *why,
                     size_t nwhy)
{
    void *f = field(sec, k);
    char lo[32], hi[32];
    fmt_bound(lo, sizeof lo, k->min);
    fmt_bound(hi, sizeof hi, k->max);
    switch (k->type) {
    case CFG_INT:
    case CFG_U64: {
        char *end;
        errno = 0;
        if (*v == '-' && k->type == CFG_U64) {
            snprintf(why, nwhy, "expected a non-negative integer, found '%s'", v);
            return -1;
        }
        unsigned long long u = 0;
        long long s = 0;
        if (k->type == CFG_U64)
            u = strtoull(v, &end, 0);
        else
            s = strtoll(v, &end, 0);
        if (end == v || *end || errno) {
            snprintf(why, nwhy, "expected an integer, found '%s'", v);
            return -1;
        }
        double d = k->type == CFG_U64 ? (double)u : (double)s;
        if (d < k->min || d > k->max) {
            snprintf(why, nwhy, "value %s out of range [%s, %s]", v, lo, hi);
            return -1;
        }
        if (k->type == CFG_U64)
            *(uint64_t *)f = (uint64_t)u;
        else
            *(int *)f = (int)s;
        return 0;
    }
    case CFG_DOUBLE: {
        char *end;
        errno = 0;
        double d = strtod(v, &end);
        if (end == v || *end || errno || !isfinite(d)) {
            snprintf(why, nwhy, "expected a number, found '%s'", v);
            return -1;
        }
        if (d < k->min || d > k->max) {
            snprintf(why, nwhy, "value %s out of range [%s, %s]", v, lo, hi);
            return -1;
        }
        *(double *)f = d;
        return 0;
    }
    case CFG_BOOL:
        if (parse_bool(v, (int *)f) < 0) {
            snprintf(why, nwhy, "expected true or false, found '%s'", v);
            return -1;
        }
        return 0;
    case CFG_ENUM:
        if (parse_enum(k->choices, v, (int *)f) < 0) {
            snprintf(why, nwhy, "expected one of %s, found '%s'", k->choices, v);
            return -1;
        }
        return 0;
    case CFG_STRING:
        if (strlen(v) >= CFG_STRING_MAX) {
            snprintf(why, nwhy, "string longer than %d characters", CFG_STRING_MAX - 1);
            return -1;
        }
        strcpy((char *)f, v);
        return 0;
    }
    snprintf(why, nwhy, "unknown type");
    return -1;
}

/* Formats key k's current value. */
static void get_value(const CfgSection *sec, const CfgKey *k, char *buf, size_t n)
{
    const void *f = field(sec, k);
    switch (k->type) {
    case CFG_INT: snprintf(buf, n, "%d", *(const int *)f); break;
    case CFG_U64: snprintf(buf, n, "%llu", (unsigned long long)*(const uint64_t *)f); break;
    case CFG_DOUBLE: fmt_double(buf, n, *(const double *)f); break;
    case CFG_BOOL: snprintf(buf, n, "%s", *(const int *)f ? "true" : "false"); break;
    case CFG_ENUM: enum_name(k->choices, *(const int *)f, buf, n); break;
    case CFG_STRING: snprintf(buf, n, "%s", (const char *)f); break;
    }
}

static int ensure_seen(CfgSet *set)
{
    if (set->seen)
        return 0;
    int n = total_keys(set);
    set->seen = calloc((size_t)(n ? n : 1), 1);
    return set->seen ? 0 : -1;
}

int cfg_set_defaults(CfgSet *set, Status *st)
{
    char why[256];
    for (int s = 0; s < set->n_sections; s++) {
        const CfgSection *sec = &set->sections[s];
        for (int k = 0; k < sec->n_keys; k++)
            if (set_value(sec, &sec->keys[k], sec->keys[k].def, why, sizeof why) < 0)
                return st_fail(st, ST_CONFIG, "built-in default [%s] %s: %s", sec->name,
                               sec->keys[k].key, why);
    }
    return 0;
}

void cfg_set_identity_zeros(CfgSet *set)
{
    for (int s = 0; s < set->n_sections; s++) {
        const CfgSection *sec = &set->sections[s];
        for (int k = 0; k < sec->n_keys; k++) {
            const CfgKey *key = &sec->keys[k];
            if (!(key->flags & CFG_IDENTITY_UNLESS_ZERO))
                continue;
            void *f = field(sec, key);
            switch (key->type) {
            case CFG_U64:
                *(uint64_t *)f = 0;
                break;
            case CFG_DOUBLE:
                *(double *)f = 0.0;
                break;
            case CFG_STRING:
                *(char *)f = '\0';
                break;
            default: /* CFG_INT, CFG_BOOL, CFG_ENUM */
                *(int *)f = 0;
                break;
            }
        }
    }
}

/* Checks and applies one (section, key, value); on failure writes the
 * message body (without location) into msg. dup_check: 1 for files. */
static int apply_one(CfgSet *set, const char *section, const char *name, const char *value,
                     int dup_check, char *msg, size_t nmsg)
{
    int s = find_section(set, section);
    if (s < 0) {
        const char *cands[64];
        int nc = 0;
        for (int i = 0; i < set->n_sections && nc < 64; i++)
            cands[nc++] = set->sections[i].name;
        char hint[96];
        suggest(hint, sizeof hint, section, cands, nc);
        snprintf(msg, nmsg, "[%s]: unknown section%s", section, hint);
        return -1;
    }
    const CfgSection *sec = &set->sections[s];
    int k = find_key(sec, name);
    if (k < 0) {
        const char *cands[256];
        int nc = 0;
        for (int i = 0; i < sec->n_keys && nc < 256; i++)
            cands[nc++] = sec->keys[i].key;
        char hint[96];
        suggest(hint, sizeof hint, name, cands, nc);
        snprintf(msg, nmsg, "[%s] %s: unknown key%s", section, name, hint);
        return -1;
    }
    int slot = key_slot(set, s, k);
    if (dup_check && set->seen[slot] == CFG_FROM_TEXT) {
        snprintf(msg, nmsg, "[%s] %s: duplicate key", section, name);
        return -1;
    }
    char why[512];
    if (set_value(sec, &sec->keys[k], value, why, sizeof why) < 0) {
        snprintf(msg, nmsg, "[%s] %s: %s", section, name, why);
        return -1;
    }
    set->seen[slot] = dup_check ? CFG_FROM_TEXT : CFG_FROM_SET;
    return 0;
}

typedef struct ParseCtx {
    CfgSet *set;
    char msg[768];
    int failed;
} ParseCtx;

static int on_ini_pair(void *user, const char *section, const char *name, const char *value)
{
    ParseCtx *ctx = user;
    if (ctx->failed)
        return 1; /* only the first error is reported */
    if (apply_one(ctx->set, section, name, value, 1, ctx->msg, sizeof ctx->msg) < 0) {
        ctx->failed = 1;
        return 0;
    }
    return 1;
}

int cfg_load_text(CfgSet *set, const char *text, const char *origin, Status *st)
{
    if (ensure_seen(set) < 0)
        return st_fail(st, ST_NOMEM, "%s: out of memory", origin);
    memset(set->seen, 0, (size_t)total_keys(set));
    ParseCtx ctx = {.set = set, .failed = 0};
    ctx.msg[0] = '\0';
    int line = ini_parse_string(text, on_ini_pair, &ctx);
    if (line != 0) {
        if (line < 0)
            return st_fail(st, ST_CONFIG, "%s: cannot parse", origin);
        if (!ctx.failed)
            return st_fail(st, ST_CONFIG, "%s:%d: expected '[section]' or 'key = value'", origin,
                           line);
        return st_fail(st, ST_CONFIG, "%s:%d: %s", origin, line, ctx.msg);
    }
    return 0;
}

int cfg_load_file(CfgSet *set, const char *path, char **text_out, Status *st)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return st_fail(st, ST_IO, "%s: cannot open config: %s", path, strerror(errno));
    size_t cap = 4096, len = 0;
    char *text = malloc(cap);
    if (!text) {
        fclose(f);
        return st_fail(st, ST_NOMEM, "%s: out of memory", path);
    }
    size_t got;
    while ((got = fread(text + len, 1, cap - len - 1, f)) > 0) {
        len += got;
        if (len + 1 == cap) {
            if (cap > (64u << 20)) {
                free(text);
                fclose(f);
                return st_fail(st, ST_CONFIG, "%s: config larger than 64 MiB", path);
            }
            char *p = realloc(text, cap * 2);
            if (!p) {
                free(text);
                fclose(f);
                return st_fail(st, ST_NOMEM, "%s: out of memory", path);
            }
            text = p;
            cap *= 2;
        }
    }
    int err = ferror(f);
    fclose(f);
    if (err) {
        free(text);
        return st_fail(st, ST_IO, "%s: read error", path);
    }
    text[len] = '\0';
    if (memchr(text, '\0', len)) {
        free(text);
        return st_fail(st, ST_CONFIG, "%s: not a text file (contains a NUL byte)", path);
    }
    int rc = cfg_load_text(set, text, path, st);
    if (rc == 0 && text_out)
        *text_out = text;
    else
        free(text);
    return rc;
}

int cfg_apply_override(CfgSet *set, const char *assignment, Status *st)
{
    const char *eq = strchr(assignment, '=');
    const char *dot = strchr(assignment, '.');
    if (!eq || !dot || dot > eq || dot == assignment || dot + 1 == eq)
        return st_fail(st, ST_CONFIG, "--set %s: expected section.key=value", assignment);
    char section[128], name[128], value[CFG_STRING_MAX + 1];
    size_t ls = (size_t)(dot - assignment), lk = (size_t)(eq - dot - 1);
    if (ls >= sizeof section || lk >= sizeof name || strlen(eq + 1) >= sizeof value)
        return st_fail(st, ST_CONFIG, "--set %s: too long", assignment);
    memcpy(section, assignment, ls);
    section[ls] = '\0';
    memcpy(name, dot + 1, lk);
    name[lk] = '\0';
    /* trim spaces around the value, as inih does for files */
    const char *v = eq + 1;
    while (isspace((unsigned char)*v))
        v++;
    snprintf(value, sizeof value, "%s", v);
    for (size_t n = strlen(value); n > 0 && isspace((unsigned char)value[n - 1]); n--)
        value[n - 1] = '\0';
    char msg[768];
    if (ensure_seen(set) < 0)
        return st_fail(st, ST_NOMEM, "--set %s: out of memory", assignment);
    if (apply_one(set, section, name, value, 0, msg, sizeof msg) < 0)
        return st_fail(st, ST_CONFIG, "--set %s: %s", assignment, msg);
    return 0;
}

/* Key k's default (text: k->def) or the type's zero (text NULL) as
 * get_value would format it (a default is parsed into a scratch field
 * first, so "1.0" and "1" compare equal). */
static void value_text(const CfgKey *k, const char *text, char *buf, size_t n)
{
    union {
        int i;
        uint64_t u;
        double d;
        char s[CFG_STRING_MAX];
    } v;
    memset(&v, 0, sizeof v);
    CfgKey kk = *k;
    kk.offset = 0;
    CfgSection sec = {"", &kk, 1, &v};
    char why[256];
    if (text && set_value(&sec, &kk, text, why, sizeof why) < 0)
        snprintf(buf, n, "%s", text);
    else
        get_value(&sec, &kk, buf, n);
}

/* Is the key part of the canonical (identity) dump with this value? */
static int in_identity(const CfgKey *key, const char *val)
{
    if (key->flags & CFG_NOT_IDENTITY)
        return 0;
    if (key->flags & (CFG_IDENTITY_UNLESS_DEFAULT | CFG_IDENTITY_UNLESS_ZERO)) {
        char base[CFG_STRING_MAX + 32];
        value_text(key, (key->flags & CFG_IDENTITY_UNLESS_ZERO) ? NULL : key->def, base, sizeof base);
        return strcmp(base, val) != 0;
    }
    return 1;
}

void cfg_dump(const CfgSet *set, FILE *out, int identity_only)
{
    char val[CFG_STRING_MAX + 32];
    for (int s = 0; s < set->n_sections; s++) {
        const CfgSection *sec = &set->sections[s];
        fprintf(out, "%s[%s]\n", s ? "\n" : "", sec->name);
        for (int k = 0; k < sec->n_keys; k++) {
            const CfgKey *key = &sec->keys[k];
            get_value(sec, key, val, sizeof val);
            if (identity_only && !in_identity(key, val))
                continue;
            if (identity_only)
                fprintf(out, "%s = %s\n", key->key, val);
            else
                fprintf(out, "%s = %s  ; [%s%s%s] %s\n", key->key, val, type_name(key->type),
                        key->unit[0] ? ", " : "", key->unit, key->doc);
        }
    }
}

char *cfg_dump_string(const CfgSet *set, int identity_only)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f)
        return NULL;
    cfg_dump(set, f, identity_only);
    if (fclose(f) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

/* Escapes '|' for Markdown table cells. */
static void md_cell(FILE *out, const char *s)
{
    for (; *s; s++) {
        if (*s == '|')
            fputs("\\|", out);
        else
            fputc(*s, out);
    }
}

void cfg_markdown(const CfgSet *set, FILE *out)
{
    char def[CFG_STRING_MAX + 32], lo[32], hi[32];
    for (int s = 0; s < set->n_sections; s++) {
        const CfgSection *sec = &set->sections[s];
        fprintf(out, "%s## [%s]\n\n", s ? "\n" : "", sec->name);
        fprintf(out, "| key | type | unit | default | min | max | doc |\n");
        fprintf(out, "|---|---|---|---|---|---|---|\n");
        for (int k = 0; k < sec->n_keys; k++) {
            const CfgKey *key = &sec->keys[k];
            snprintf(def, sizeof def, "%s", key->def);
            int numeric = key->type == CFG_INT || key->type == CFG_U64 || key->type == CFG_DOUBLE;
            if (numeric) {
                fmt_bound(lo, sizeof lo, key->min);
                fmt_bound(hi, sizeof hi, key->max);
            } else {
                snprintf(lo, sizeof lo, "-");
                snprintf(hi, sizeof hi, "-");
            }
            fprintf(out, "| `%s` | ", key->key);
            md_cell(out, key->type == CFG_ENUM ? key->choices : type_name(key->type));
            fprintf(out, " | %s | `%s` | %s | %s | ", key->unit[0] ? key->unit : "-", def, lo, hi);
            md_cell(out, key->doc);
            if (key->flags & CFG_NOT_IDENTITY)
                fprintf(out, " (not part of the run identity)");
            else if (key->flags & CFG_IDENTITY_UNLESS_DEFAULT)
                fprintf(out, " (part of the run identity only when not at its default)");
            else if (key->flags & CFG_IDENTITY_UNLESS_ZERO) {
                char zero[CFG_STRING_MAX + 32];
                value_text(key, NULL, zero, sizeof zero);
                fprintf(out, " (part of the run identity only when not %s)", zero);
            }
            fprintf(out, " |\n");
        }
    }
}

uint64_t cfg_fnv1a(const void *data, size_t n, uint64_t h)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

uint64_t cfg_identity_hash(const CfgSet *set)
{
    char *text = cfg_dump_string(set, 1);
    if (!text)
        return 0;
    uint64_t h = cfg_fnv1a(text, strlen(text), CFG_FNV_OFFSET);
    free(text);
    return h;
}

int cfg_key_origin(const CfgSet *set, const char *section, const char *key)
{
    int s = find_section(set, section);
    int k = s < 0 ? -1 : find_key(&set->sections[s], key);
    if (k < 0)
        return -1;
    return set->seen ? set->seen[key_slot(set, s, k)] : CFG_FROM_DEFAULT;
}

void cfg_set_release(CfgSet *set)
{
    if (!set)
        return;
    free(set->seen);
    set->seen = NULL;
}
