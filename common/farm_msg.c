/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "farm_msg.h"

#include <stdlib.h>

#include "common/wire.h"

int farm_msg_task_encode(const Genome *g, int32_t generation, uint32_t kind, uint8_t **buf,
                         size_t *cap, size_t *len, Status *st)
{
    if (kind >= FARM_TASK_N)
        return st_fail(st, ST_INVALID, "task message: kind %u unknown", (unsigned)kind);
    size_t n = FARM_MSG_HEADER + wire_genome_size(g);
    if (n > *cap) {
        uint8_t *b = realloc(*buf, n);
        if (!b)
            return st_fail(st, ST_NOMEM, "task message: out of memory for %zu bytes", n);
        *buf = b;
        *cap = n;
    }
    uint32_t u = (uint32_t)generation;
    for (int k = 0; k < 4; k++) {
        (*buf)[k] = (uint8_t)(u >> (8 * k));
        (*buf)[4 + k] = (uint8_t)(kind >> (8 * k));
    }
    int rc = wire_genome_encode(g, *buf + FARM_MSG_HEADER, n - FARM_MSG_HEADER, st);
    if (!rc)
        *len = n;
    return rc;
}

int farm_msg_task_decode(const uint8_t *buf, size_t len, int32_t *generation, uint32_t *kind,
                         Genome *g, Status *st)
{
    if (len < FARM_MSG_HEADER)
        return st_fail(st, ST_FORMAT, "task message: %zu bytes, not a task header", len);
    uint32_t u = 0, k32 = 0;
    for (int k = 0; k < 4; k++) {
        u |= (uint32_t)buf[k] << (8 * k);
        k32 |= (uint32_t)buf[4 + k] << (8 * k);
    }
    if (k32 >= FARM_TASK_N)
        return st_fail(st, ST_FORMAT, "task message: kind %u unknown (this build serves 0..%d)",
                       (unsigned)k32, FARM_TASK_N - 1);
    int rc = wire_genome_decode(g, buf + FARM_MSG_HEADER, len - FARM_MSG_HEADER, st);
    if (!rc) {
        *generation = (int32_t)u;
        *kind = k32;
    }
    return rc;
}
