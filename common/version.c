/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "version.h"

#ifndef MM_VERSION
#define MM_VERSION "0.0.0"
#endif
#ifndef MM_GIT_REV
#define MM_GIT_REV "unknown"
#endif

const char *mm_version(void) { return MM_VERSION; }
const char *mm_git_rev(void) { return MM_GIT_REV; }
