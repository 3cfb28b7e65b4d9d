/* SPDX-License-Identifier: GPL-3.0-or-later */
/* config.h - table-driven INI configuration (libinih underneath).
 *
 * Each module owns one table of CfgKey rows and one parameter struct with
 * a defaults function. A row names its section and key, its type, unit,
 * default (as text, parsed like a file value), bounds, one-line doc, and
 * the offset of its field in the module's struct. The same table drives
 * parsing, bounds checks, `metamorph config FILE --dump`, `--set`
 * overrides, docs/config.md's parameter reference (`config --markdown`) and
 * the run identity hash stored in checkpoints.
 *
 * Docs: a value the paper states says "paper: ..." ; one it does not
 * state says "paper: not stated" and why the default was chosen. */
#ifndef MM_CONFIG_H
#define MM_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "status.h"

typedef enum CfgType {
    CFG_INT,    /* int */
    CFG_U64,    /* uint64_t (seeds) */
    CFG_DOUBLE, /* double */
    CFG_BOOL,   /* int 0/1; accepts true/false/yes/no/on/off/1/0 */
    CFG_ENUM,   /* int index into choices "a|b|c" */
    CFG_STRING  /* char[CFG_STRING_MAX] */
} CfgType;

#define CFG_STRING_MAX 256

/* Flags. */
#define CFG_NOT_IDENTITY 1u /* does not change the trajectory (stop
                               generation, paths, verbosity, checkpoint
                               interval): left out of the run hash */
#define CFG_IDENTITY_UNLESS_DEFAULT 2u /* part of the run hash (and of the
                               canonical dump) only when its value is not
                               its default: for keys added after runs were
                               made whose default does what those runs did,
                               so their checkpoints keep their hash and
                               bytes */
#define CFG_IDENTITY_UNLESS_ZERO 4u /* the same against the type's zero
                               (0, false, an enum's first choice, "")
                               instead of the default: for such a key
                               whose default has since moved on, so a
                               config at the new default has a new
                               identity and the old runs' value still
                               gives their old one */

typedef struct CfgKey {
    const char *key;
    CfgType type;
    const char *unit;  /* "" when dimensionless */
    const char *def;   /* default, as text */
    double min, max;   /* inclusive bounds for INT/U64/DOUBLE */
    const char *choices; /* CFG_ENUM: "a|b|c" */
    size_t offset;     /* offsetof(ModuleParams, field) */
    unsigned flags;
    const char *doc;
} CfgKey;

/* One module's section: its name, its rows, and where its struct lives. */
typedef struct CfgSection {
    const char *name;
    const CfgKey *keys;
    int n_keys;
    void *base;
} CfgSection;

typedef struct CfgSet {
    CfgSection *sections;
    int n_sections;
    /* Internal: per key, where its value came from (CfgOrigin), for
       duplicate detection and cfg_key_origin. */
    unsigned char *seen;
} CfgSet;

/* Where a key's value came from. */
typedef enum CfgOrigin {
    CFG_FROM_DEFAULT = 0, /* the table's default */
    CFG_FROM_TEXT = 1,    /* the file (or text) loaded last */
    CFG_FROM_SET = 2      /* a --set override */
} CfgOrigin;

/* Writes every key's default into its struct. Returns 0, or ST_CONFIG if
 * a table default does not parse (a programming error, reported in st). */
int cfg_set_defaults(CfgSet *set, Status *st);

/* Writes the type's zero into every CFG_IDENTITY_UNLESS_ZERO key: what a
 * canonical (identity) dump that leaves such a key out says. Apply it
 * after cfg_set_defaults and before loading a checkpoint's config_resolved
 * (or its original text), so that a run made before the key's default
 * moved is read back as it ran. Cannot fail. */
void cfg_set_identity_zeros(CfgSet *set);

/* Parses an INI file into the set's structs (defaults must be applied
 * first). Unknown section or key, wrong type, out-of-range value or a
 * duplicate key fail with ST_CONFIG and one line like
 * "configs/x.ini:12: [sim] k_sprng: unknown key (did you mean k_spring?)".
 * If text_out is non-NULL it receives the file's text (malloc'ed, caller
 * frees) for echoing into checkpoints. */
int cfg_load_file(CfgSet *set, const char *path, char **text_out, Status *st);

/* Same as cfg_load_file on text already in memory; `origin` names it in
 * messages. */
int cfg_load_text(CfgSet *set, const char *text, const char *origin, Status *st);

/* Applies one override "section.key=value" (from --set). Same checks and
 * message form, with "--set" as the location. */
int cfg_apply_override(CfgSet *set, const char *assignment, Status *st);

/* Writes every key with its resolved value as INI, with unit and doc as
 * comments. With identity_only, keys flagged CFG_NOT_IDENTITY, and those
 * flagged CFG_IDENTITY_UNLESS_DEFAULT that hold their default, are left
 * out and comments omitted: the canonical text the run hash is taken of. */
void cfg_dump(const CfgSet *set, FILE *out, int identity_only);

/* Same as cfg_dump into a malloc'ed string (caller frees); NULL on
 * allocation failure. */
char *cfg_dump_string(const CfgSet *set, int identity_only);

/* Writes the parameter reference as Markdown tables (one per section). */
void cfg_markdown(const CfgSet *set, FILE *out);

/* FNV-1a 64 of the canonical identity dump: equal for configs that give
 * the same trajectory whatever their comments, order, stop generation or
 * paths. Returns 0 on allocation failure. */
uint64_t cfg_identity_hash(const CfgSet *set);

/* FNV-1a 64 of a byte range (also used for genome and file hashes). */
uint64_t cfg_fnv1a(const void *data, size_t n, uint64_t h);
#define CFG_FNV_OFFSET 0xcbf29ce484222325ULL

/* Where section.key's current value came from (CfgOrigin), or -1 for a
 * key the set does not have. Cannot fail. */
int cfg_key_origin(const CfgSet *set, const char *section, const char *key);

/* Releases internal state. Accepts NULL. */
void cfg_set_release(CfgSet *set);

#endif
