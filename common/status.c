/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "status.h"

#include <stdarg.h>
#include <stdio.h>

void st_clear(Status *st)
{
    if (!st)
        return;
    st->code = ST_OK;
    st->msg[0] = '\0';
}

int st_fail(Status *st, int code, const char *fmt, ...)
{
    if (!st)
        return code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(st->msg, sizeof st->msg, fmt, ap);
    va_end(ap);
    st->code = code;
    return code;
}

const char *st_code_name(int code)
{
    static const char *names[] = {"ok",    "io",    "config",  "format", "mpi",
                                  "nomem", "usage", "invalid", "refused"};
    if (code < 0 || code >= (int)(sizeof names / sizeof names[0]))
        return "unknown";
    return names[code];
}
