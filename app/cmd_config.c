/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_config.c - `metamorph config [FILE] (--dump | --markdown | --hash)`. */
#include <stdio.h>
#include <string.h>

#include "app/app.h"
#include "app/cmd.h"

int cmd_config(int argc, char **argv)
{
    const char *path = NULL;
    int dump = 0, markdown = 0, hash = 0;
    const ArgOpt opts[] = {
        {"--dump", ARG_FLAG, &dump, 0, 0, 0, NULL, NULL},
        {"--markdown", ARG_FLAG, &markdown, 0, 0, 0, NULL, NULL},
        {"--hash", ARG_FLAG, &hash, 0, 0, 0, NULL, NULL},
    };
    const ArgSpec spec = {"config", "config [FILE] (--dump | --markdown | --hash)", opts, 3, &path, 1,
                          NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    if (dump + markdown + hash > 1) {
        fprintf(stderr, "metamorph: config: give one of --dump, --markdown and --hash\n");
        return 2;
    }
    enum { DUMP, MARKDOWN, HASH } mode = hash ? HASH : markdown ? MARKDOWN : DUMP;
    AppConfig app;
    Status st;
    st_clear(&st);
    int rc = app_config_load(&app, path, &st);
    if (rc) {
        fprintf(stderr, "%s\n", st.msg);
        app_config_release(&app);
        return app_exit_code(rc);
    }
    if (mode == DUMP) {
        printf("; resolved configuration%s%s\n", path ? " of " : " (defaults)", path ? path : "");
        cfg_dump(&app.set, stdout, 0);
    } else if (mode == MARKDOWN)
        cfg_markdown(&app.set, stdout);
    else
        printf("%016llx\n", (unsigned long long)cfg_identity_hash(&app.set));
    app_config_release(&app);
    return 0;
}
