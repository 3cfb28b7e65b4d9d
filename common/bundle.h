/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bundle.h - a set of named flat arrays: how a module hands its whole
 * state to the checkpoint writer (each array becomes one HDF5 dataset,
 * readable with h5dump and h5py) and gets it back on resume.
 *
 * A bundle owns copies of its arrays. Names are short paths relative to
 * the module's group ("species/age"). */
#ifndef MM_BUNDLE_H
#define MM_BUNDLE_H

#include <stddef.h>
#include <stdint.h>

typedef enum BundleType { BUNDLE_I64 = 0, BUNDLE_F64 = 1, BUNDLE_U8 = 2, BUNDLE_U64 = 3 } BundleType;

#define BUNDLE_MAX_ARRAYS 64
#define BUNDLE_NAME_MAX 64

typedef struct BundleArray {
    char name[BUNDLE_NAME_MAX];
    BundleType type;
    size_t n;    /* elements */
    size_t cols; /* 0: a 1-D array; else a 2-D one of n / cols rows of cols, row-major */
    void *data;  /* owned; NULL when n == 0 */
} BundleArray;

typedef struct Bundle {
    int count;
    BundleArray arr[BUNDLE_MAX_ARRAYS];
} Bundle;

/* Empties b (no allocation). */
void bundle_init(Bundle *b);
/* Frees every array. Accepts NULL. */
void bundle_free(Bundle *b);
/* Appends a copy of data[0..n) under name. Returns 0, or -1 when the
 * bundle is full, the name is taken or too long, or allocation fails. */
int bundle_put(Bundle *b, const char *name, BundleType type, const void *data, size_t n);
/* The same for a 2-D array of rows x cols elements (cols >= 1), row-major. */
int bundle_put_rows(Bundle *b, const char *name, BundleType type, const void *data, size_t rows,
                    size_t cols);
/* Finds an array by name and type; NULL when absent or of another type. */
const BundleArray *bundle_get(const Bundle *b, const char *name, BundleType type);
/* Size in bytes of one element of type t. */
size_t bundle_elem_size(BundleType t);

#endif
