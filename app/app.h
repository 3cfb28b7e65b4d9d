/* SPDX-License-Identifier: GPL-3.0-or-later */
/* app.h - config loading: the entry point's view of the whole
 * configuration, one struct per module, one CfgSection per module table.
 * This is the one place that knows every module (only the entry
 * point knows both master/ and worker/: tools/check-layers.sh). The subcommands
 * (app/cmd.h) and the benchmarks (bench/) load their config through it;
 * it is the only app/ header bench/ may include (`make check-layers`).
 *
 * To add a module's section: add its params struct to AppConfig and one
 * line to the section list in app.c. */
#ifndef MM_APP_H
#define MM_APP_H

#include "common/args.h"
#include "common/config.h"
#include "common/status.h"
#include "master/master.h"
#include "master/run_config.h"
#include "worker/sim/sim.h"
#include "worker/body/body.h"
#include "worker/evaluate/eval.h"
#include "master/neat/neat.h"
#include "worker/develop/dev.h"

#define APP_MAX_SECTIONS 16
#define APP_MAX_SETS 64

typedef struct AppConfig {
    RunParams run;
    NeatParams neat;
    BodyParams body;
    EvalParams eval;
    DevParams dev;
    SimParams sim;
    FarmParams farm;
    /* module params are added here */

    CfgSection sections[APP_MAX_SECTIONS];
    CfgSet set;
    char path[4096];  /* the config file, "" for defaults only */
    char *text;       /* the file's text, owned; NULL for defaults only */
} AppConfig;

/* --set overrides collected from the command line by main() before the
 * subcommand runs; every subcommand's app_config_load applies them. */
extern const char *app_sets[APP_MAX_SETS];
extern int app_n_sets;

/* Builds the section list and applies defaults (no file). */
int app_config_defaults(AppConfig *app, Status *st);
/* Defaults, then the file at path (NULL: none), then every --set. */
int app_config_load(AppConfig *app, const char *path, Status *st);
/* Defaults (with every CFG_IDENTITY_UNLESS_ZERO key at its zero: a
 * checkpoint's config_resolved leaves such a key out when it ran at its
 * zero), then a checkpoint's config text (its config_resolved; or, for a
 * checkpoint written before config_resolved existed, and so before any
 * such key, its config_text; NULL or "" for that baseline only; origin
 * names it in errors), then every --set. */
int app_config_load_text(AppConfig *app, const char *text, const char *origin, Status *st);
/* Releases the text and parser state. Accepts NULL. */
void app_config_release(AppConfig *app);

/* The flags of a subcommand or benchmark through common/args.h: 0, or 2
 * after printing its one line "metamorph: CMD: ..." on stderr. */
int app_args(const ArgSpec *spec, int argc, char **argv);

/* Exit status of a Status code: config and usage errors exit 2. */
int app_exit_code(int status_code);

#endif
