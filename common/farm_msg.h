/* farm_msg.h - the task message of the master/worker protocol: one
 * genome and the generation it belongs to.
 *
 * Layout: u32 generation (little-endian), u32 0, then the genome's wire
 * image (common/wire.h). Results travel as wire_result images; STOP is an
 * empty message; ERROR is one line of text (common/comm.h tags). */
#ifndef MM_FARM_MSG_H
#define MM_FARM_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "common/genome.h"
#include "common/status.h"

#define FARM_MSG_HEADER 8

/* Encodes (generation, g) into *buf (grown with realloc as needed; *cap
 * its size), *len the message size. 0, ST_NOMEM or ST_INVALID. */
int farm_msg_task_encode(const Genome *g, int32_t generation, uint8_t **buf, size_t *cap,
                         size_t *len, Status *st);
/* Decodes a task message into *generation and g (replaced). ST_FORMAT on
 * a malformed message (g unchanged). */
int farm_msg_task_decode(const uint8_t *buf, size_t len, int32_t *generation, Genome *g,
                         Status *st);

#endif
