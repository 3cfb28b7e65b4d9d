/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "bundle.h"

#include <stdlib.h>
#include <string.h>

void bundle_init(Bundle *b) { memset(b, 0, sizeof *b); }

void bundle_free(Bundle *b)
{
    if (!b)
        return;
    for (int i = 0; i < b->count; i++)
        free(b->arr[i].data);
    bundle_init(b);
}

size_t bundle_elem_size(BundleType t) { return t == BUNDLE_U8 ? 1 : 8; }

int bundle_put(Bundle *b, const char *name, BundleType type, const void *data, size_t n)
{
    if (b->count >= BUNDLE_MAX_ARRAYS || strlen(name) >= BUNDLE_NAME_MAX)
        return -1;
    for (int i = 0; i < b->count; i++)
        if (strcmp(b->arr[i].name, name) == 0)
            return -1;
    BundleArray *a = &b->arr[b->count];
    a->data = NULL;
    if (n) {
        size_t bytes = n * bundle_elem_size(type);
        a->data = malloc(bytes);
        if (!a->data)
            return -1;
        memcpy(a->data, data, bytes);
    }
    strcpy(a->name, name);
    a->type = type;
    a->n = n;
    a->cols = 0;
    b->count++;
    return 0;
}

int bundle_put_rows(Bundle *b, const char *name, BundleType type, const void *data, size_t rows,
                    size_t cols)
{
    if (cols < 1 || bundle_put(b, name, type, data, rows * cols))
        return -1;
    b->arr[b->count - 1].cols = cols;
    return 0;
}

const BundleArray *bundle_get(const Bundle *b, const char *name, BundleType type)
{
    for (int i = 0; i < b->count; i++)
        if (strcmp(b->arr[i].name, name) == 0)
            return b->arr[i].type == type ? &b->arr[i] : NULL;
    return NULL;
}
