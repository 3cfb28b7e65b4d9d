#include "farm_msg.h"

#include <stdlib.h>

#include "common/wire.h"

int farm_msg_task_encode(const Genome *g, int32_t generation, uint8_t **buf, size_t *cap,
                         size_t *len, Status *st)
{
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
        (*buf)[4 + k] = 0;
    }
    int rc = wire_genome_encode(g, *buf + FARM_MSG_HEADER, n - FARM_MSG_HEADER, st);
    if (!rc)
        *len = n;
    return rc;
}

int farm_msg_task_decode(const uint8_t *buf, size_t len, int32_t *generation, Genome *g,
                         Status *st)
{
    if (len < FARM_MSG_HEADER || buf[4] || buf[5] || buf[6] || buf[7])
        return st_fail(st, ST_FORMAT, "task message: %zu bytes, not a task header", len);
    uint32_t u = 0;
    for (int k = 0; k < 4; k++)
        u |= (uint32_t)buf[k] << (8 * k);
    int rc = wire_genome_decode(g, buf + FARM_MSG_HEADER, len - FARM_MSG_HEADER, st);
    if (!rc)
        *generation = (int32_t)u;
    return rc;
}
