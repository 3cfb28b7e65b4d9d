/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "app/app.h"

#include <stdio.h>

#include <stdlib.h>
#include <string.h>

const char *app_sets[APP_MAX_SETS];
int app_n_sets;

int app_config_defaults(AppConfig *app, Status *st)
{
    memset(app, 0, sizeof *app);
    int n = 0;
    app->sections[n++] = (CfgSection){"run", run_cfg_keys, run_cfg_n_keys, &app->run};
    app->sections[n++] = (CfgSection){"neat", neat_cfg_keys, neat_cfg_n_keys, &app->neat};
    app->sections[n++] = (CfgSection){"body", body_cfg_keys, body_cfg_n_keys, &app->body};
    app->sections[n++] = (CfgSection){"eval", eval_cfg_keys, eval_cfg_n_keys, &app->eval};
    app->sections[n++] = (CfgSection){"dev", dev_cfg_keys, dev_cfg_n_keys, &app->dev};
    app->sections[n++] = (CfgSection){"sim", sim_cfg_keys, sim_cfg_n_keys, &app->sim};
    app->sections[n++] = (CfgSection){"farm", farm_cfg_keys, farm_cfg_n_keys, &app->farm};
    /* module sections are added here */
    app->set.sections = app->sections;
    app->set.n_sections = n;
    return cfg_set_defaults(&app->set, st);
}

/* [eval] scenario against [eval] stages (eval_params_resolve), each named
 * by where it was set: origin (the file or text) or --set. */
static int resolve_eval(AppConfig *app, const char *origin, Status *st)
{
    const char *where[2];
    const char *keys[2] = {"scenario", "stages"};
    for (int k = 0; k < 2; k++) {
        int o = cfg_key_origin(&app->set, "eval", keys[k]);
        where[k] = o == CFG_FROM_TEXT ? origin : o == CFG_FROM_SET ? "--set" : NULL;
    }
    return eval_params_resolve(&app->eval, &app->dev, where[0], where[1], st);
}

int app_config_load(AppConfig *app, const char *path, Status *st)
{
    int rc = app_config_defaults(app, st);
    if (rc)
        return rc;
    if (path) {
        snprintf(app->path, sizeof app->path, "%s", path);
        rc = cfg_load_file(&app->set, path, &app->text, st);
        if (rc)
            return rc;
    }
    for (int i = 0; i < app_n_sets; i++) {
        rc = cfg_apply_override(&app->set, app_sets[i], st);
        if (rc)
            return rc;
    }
    return resolve_eval(app, path ? path : "defaults", st);
}

int app_config_load_text(AppConfig *app, const char *text, const char *origin, Status *st)
{
    int rc = app_config_defaults(app, st);
    if (!rc)
        cfg_set_identity_zeros(&app->set); /* a key the text leaves out ran at its zero */
    if (!rc && text && *text)
        rc = cfg_load_text(&app->set, text, origin, st);
    for (int i = 0; !rc && i < app_n_sets; i++)
        rc = cfg_apply_override(&app->set, app_sets[i], st);
    return rc ? rc : resolve_eval(app, origin, st);
}

void app_config_release(AppConfig *app)
{
    if (!app)
        return;
    free(app->text);
    app->text = NULL;
    cfg_set_release(&app->set);
}

int app_exit_code(int code)
{
    if (code == ST_OK)
        return 0;
    if (code == ST_CONFIG || code == ST_USAGE)
        return 2;
    return 1;
}

int app_args(const ArgSpec *spec, int argc, char **argv)
{
    Status st;
    st_clear(&st);
    if (!args_parse(spec, argc, argv, &st))
        return 0;
    fprintf(stderr, "metamorph: %s\n", st.msg);
    return 2;
}
