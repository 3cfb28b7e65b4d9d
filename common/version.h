/* SPDX-License-Identifier: GPL-3.0-or-later */
/* version.h - the program's version and the git revision it was built
 * from (checkpoints record the revision; a resume from another one warns). */
#ifndef MM_VERSION_H
#define MM_VERSION_H

/* Static strings; cannot fail. */
const char *mm_version(void);
const char *mm_git_rev(void);

#endif
