/* SPDX-License-Identifier: GPL-3.0-or-later */
/* main.c - `metamorph SUBCOMMAND ...`: dispatch, --version, help, and the
 * --set overrides every subcommand accepts. */
#include <stdio.h>
#include <string.h>

#include "app/app.h"
#include "app/cmd.h"
#include "bench/bench.h"
#include "common/version.h"

typedef struct Command {
    const char *name;
    AppCommand fn;
    const char *usage;
} Command;

static const Command commands[] = {
    {"evolve", cmd_evolve, "evolve CONFIG --out DIR [--resume] [--generations N] [--seed S] [--quiet] [--stop-file PATH]"},
    {"eval", cmd_eval, "eval CONFIG (--genome FILE | --random SEED [--mutations K])"},
    {"render", cmd_render, "render (CHECKPOINT [--genome best|ID] | --genome-file F) --out DIR"},
    {"inspect", cmd_inspect, "inspect FILE.h5"},
    {"export", cmd_export, "export CHECKPOINT [--genome best|ID] --out FILE.genome"},
    {"config", cmd_config, "config [FILE] (--dump | --markdown | --hash)"},
    {"bench", NULL, "bench (physics | workprecision | xor | eval | farm | develop | scaling | convergence | growth | calibrate) [options]"},
    {"help", NULL, "help"},
};

static const Command benches[] = {
    {"physics", bench_physics, "bench physics [--csv FILE]"},
    {"workprecision", bench_workprecision,
     "bench workprecision [--scene water|land] [--csv FILE] [--png FILE]"},
    {"xor", bench_xor, "bench xor [--runs N] [--seed S] [--config FILE]"},
    {"eval", bench_eval, "bench eval [CONFIG] [--csv FILE]"},
    {"farm", bench_farm, "bench farm [--csv FILE]"},
    {"develop", bench_develop, "bench develop [CONFIG] [--csv FILE] [--reps N] [--screen N]"},
    {"scaling", bench_scaling, "bench scaling [CONFIG] [--scene water|land] [--csv FILE] [--png FILE] [--all FILE]"},
    {"convergence", bench_convergence, "bench convergence CHECKPOINT [--top K] [--csv FILE] [--nudges N] [--nudge EPS]"},
    {"growth", bench_growth, "bench growth [CONFIG] [--genomes N] [--mutations K] [--checkpoint FILE [--top K]] [--csv FILE]"},
    {"calibrate", bench_calibrate, "bench calibrate [CONFIG] [--csv FILE]"},
};

#define N_OF(a) ((int)(sizeof(a) / sizeof((a)[0])))

static void help(FILE *out)
{
    fprintf(out, "metamorph %s (git %s): evolving metamorphic soft-bodied robots\n\nusage:\n",
            mm_version(), mm_git_rev());
    for (int i = 0; i < N_OF(commands); i++)
        fprintf(out, "  metamorph %s\n", commands[i].usage);
    for (int i = 0; i < N_OF(benches); i++)
        fprintf(out, "  metamorph %s\n", benches[i].usage);
    fprintf(out, "\nevery subcommand accepts --set section.key=value (repeatable);\n"
                 "`metamorph config --markdown` lists every key.\n");
}

/* Removes every "--set X" / "--set=X" from argv into app_sets. Returns
 * the new argc, or -1 with a message for a dangling --set. */
static int take_sets(int argc, char **argv)
{
    int out = 0;
    for (int i = 0; i < argc; i++) {
        const char *v = NULL;
        if (strcmp(argv[i], "--set") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "metamorph: --set needs section.key=value\n");
                return -1;
            }
            v = argv[++i];
        } else if (strncmp(argv[i], "--set=", 6) == 0) {
            v = argv[i] + 6;
        }
        if (v) {
            if (app_n_sets >= APP_MAX_SETS) {
                fprintf(stderr, "metamorph: more than %d --set overrides\n", APP_MAX_SETS);
                return -1;
            }
            app_sets[app_n_sets++] = v;
            continue;
        }
        argv[out++] = argv[i];
    }
    argv[out] = NULL;
    return out;
}

static int dispatch(const Command *table, int n, const char *kind, int argc, char **argv)
{
    for (int i = 0; i < n; i++)
        if (strcmp(argv[0], table[i].name) == 0)
            return table[i].fn(argc, argv);
    fprintf(stderr, "metamorph: unknown %s '%s' (see `metamorph help`)\n", kind, argv[0]);
    return 2;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        help(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "version") == 0) {
        printf("metamorph %s (git %s)\n", mm_version(), mm_git_rev());
        return 0;
    }
    if (strcmp(argv[1], "help") == 0 || strcmp(argv[1], "--help") == 0 ||
        strcmp(argv[1], "-h") == 0) {
        help(stdout);
        return 0;
    }
    argc = take_sets(argc - 1, argv + 1);
    argv = argv + 1;
    if (argc < 0)
        return 2;
    if (strcmp(argv[0], "bench") == 0) {
        if (argc < 2) {
            fprintf(stderr, "metamorph: bench needs a name: physics, workprecision, xor, eval, farm, develop, scaling, convergence, growth, calibrate\n");
            return 2;
        }
        return dispatch(benches, N_OF(benches), "benchmark", argc - 1, argv + 1);
    }
    return dispatch(commands, N_OF(commands), "subcommand", argc, argv);
}
