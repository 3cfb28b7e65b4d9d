/* SPDX-License-Identifier: GPL-3.0-or-later */
/* log.h - leveled log to stderr with a rank prefix under MPI.
 *
 * Lines look like "metamorph: warn: text" with one rank, and
 * "metamorph[3]: warn: text" when the job has more than one rank.
 * Library code logs and returns a Status; it never calls exit(). */
#ifndef MM_LOG_H
#define MM_LOG_H

typedef enum LogLevel { LOG_ERROR = 0, LOG_WARN = 1, LOG_INFO = 2, LOG_DEBUG = 3 } LogLevel;

/* Sets the rank prefix; rank < 0 or size <= 1 prints no rank. */
void log_set_rank(int rank, int size);
/* Messages above this level are dropped. Default LOG_INFO. */
void log_set_level(LogLevel level);
LogLevel log_get_level(void);

void log_msg(LogLevel level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#define log_error(...) log_msg(LOG_ERROR, __VA_ARGS__)
#define log_warn(...) log_msg(LOG_WARN, __VA_ARGS__)
#define log_info(...) log_msg(LOG_INFO, __VA_ARGS__)
#define log_debug(...) log_msg(LOG_DEBUG, __VA_ARGS__)

#endif
