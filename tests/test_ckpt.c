/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_ckpt.c - HDF5 checkpoints: round trip of every array type, byte-
 * identical files for identical data, the seal catches truncation and any
 * flipped byte, foreign HDF5 files are refused, atomic rotation, a write
 * error (here a file-size limit, as a full disk) keeps both checkpoints. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>
#include <hdf5.h>

#include "common/ckpt.h"
#include "common/config.h"
#include "common/rng.h"

static char g_dir[256];

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/test_ckpt.XXXXXX");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void path_in(char *out, size_t n, const char *name) { snprintf(out, n, "%s/%s", g_dir, name); }

static CkptMeta sample_meta(int64_t generation)
{
    CkptMeta m;
    memset(&m, 0, sizeof m);
    m.config_hash = "0123456789abcdef";
    m.config_text = "[run]\nseed = 3\n";
    m.config_resolved = "[run]\nseed = 3\n";
    m.git_rev = "abc123";
    m.generation = generation;
    m.scenario = "water2land";
    m.stages = "water:600, land:600";
    return m;
}

/* Two groups: one with every type, empty and nested arrays, one long
 * array (chunked + deflated). Values from a fixed stream. */
static void sample_bundles(Bundle *a, Bundle *b, uint64_t seed)
{
    Rng r;
    rng_stream(&r, seed, 0, 0, RNG_PURPOSE_TEST);
    bundle_init(a);
    bundle_init(b);
    int64_t i64[5];
    uint64_t u64[3];
    double f64[1000];
    uint8_t u8[7];
    for (int i = 0; i < 5; i++)
        i64[i] = (int64_t)rng_next(&r);
    for (int i = 0; i < 3; i++)
        u64[i] = rng_next(&r);
    for (int i = 0; i < 1000; i++)
        f64[i] = rng_normal(&r);
    for (int i = 0; i < 7; i++)
        u8[i] = (uint8_t)rng_below(&r, 256);
    assert_int_equal(bundle_put(a, "i64", BUNDLE_I64, i64, 5), 0);
    assert_int_equal(bundle_put(a, "u64", BUNDLE_U64, u64, 3), 0);
    assert_int_equal(bundle_put(a, "empty", BUNDLE_F64, NULL, 0), 0);
    assert_int_equal(bundle_put(a, "sub/u8", BUNDLE_U8, u8, 7), 0);
    assert_int_equal(bundle_put(a, "sub/deeper/f64", BUNDLE_F64, f64, 3), 0);
    assert_int_equal(bundle_put(b, "long", BUNDLE_F64, f64, 1000), 0);
    /* 2-D: a small one and one long enough to be chunked (by whole rows) */
    assert_int_equal(bundle_put_rows(b, "grid", BUNDLE_I64, i64, 2, 2), 0);
    assert_int_equal(bundle_put_rows(b, "rows", BUNDLE_F64, f64, 333, 3), 0);
}

static void assert_bundles_equal(const Bundle *want, const Bundle *got)
{
    assert_int_equal(want->count, got->count);
    for (int i = 0; i < want->count; i++) {
        const BundleArray *w = &want->arr[i];
        const BundleArray *g = bundle_get(got, w->name, w->type);
        assert_non_null(g);
        assert_int_equal(g->n, w->n);
        assert_int_equal(g->cols, w->cols);
        if (w->n) /* bit-exact: HDF5 stores the same IEEE bits */
            assert_memory_equal(g->data, w->data, w->n * bundle_elem_size(w->type));
    }
}

static int files_equal(const char *p, const char *q)
{
    FILE *a = fopen(p, "rb"), *b = fopen(q, "rb");
    int same = a && b;
    while (same) {
        int x = fgetc(a), y = fgetc(b);
        if (x != y)
            same = 0;
        if (x == EOF || y == EOF)
            break;
    }
    if (a)
        fclose(a);
    if (b)
        fclose(b);
    return same;
}

static long file_size(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 ? (long)sb.st_size : -1;
}

static void write_sample(const char *path, int64_t gen, uint64_t seed)
{
    Bundle a, b;
    sample_bundles(&a, &b, seed);
    CkptMeta m = sample_meta(gen);
    CkptGroup groups[2] = {{"alpha", &a}, {"beta", &b}};
    Status st;
    st_clear(&st);
    int rc = ckpt_write_file(path, &m, groups, 2, &st);
    if (rc)
        fprintf(stderr, "%s\n", st.msg);
    assert_int_equal(rc, 0);
    bundle_free(&a);
    bundle_free(&b);
}

static void test_ckpt_round_trip_every_type(void **state)
{
    (void)state;
    char p[512];
    path_in(p, sizeof p, "rt.h5");
    write_sample(p, 42, 1);
    Status st;
    st_clear(&st);
    CkptMeta m;
    CkptFile *f = ckpt_open(p, &m, &st);
    assert_non_null(f);
    assert_string_equal(m.format, CKPT_FORMAT);
    assert_int_equal(m.format_version, CKPT_FORMAT_VERSION);
    assert_string_equal(m.config_hash, "0123456789abcdef");
    assert_string_equal(m.config_text, "[run]\nseed = 3\n");
    assert_string_equal(m.git_rev, "abc123");
    assert_string_equal(m.scenario, "water2land");
    assert_string_equal(m.stages, "water:600, land:600");
    assert_int_equal(m.generation, 42);
    Bundle a, b, ra, rb;
    sample_bundles(&a, &b, 1);
    bundle_init(&ra);
    bundle_init(&rb);
    assert_int_equal(ckpt_read_group(f, "alpha", &ra, &st), 0);
    assert_int_equal(ckpt_read_group(f, "beta", &rb, &st), 0);
    assert_bundles_equal(&a, &ra);
    assert_bundles_equal(&b, &rb);
    Bundle none;
    bundle_init(&none);
    assert_int_equal(ckpt_read_group(f, "gamma", &none, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "group /gamma is missing"));
    ckpt_close(f);
    ckpt_meta_free(&m);
    bundle_free(&a);
    bundle_free(&b);
    bundle_free(&ra);
    bundle_free(&rb);
    bundle_free(&none);
}

static void test_ckpt_identical_data_gives_identical_bytes(void **state)
{
    (void)state;
    char p[512], q[512], r[512];
    path_in(p, sizeof p, "same1.h5");
    path_in(q, sizeof q, "same2.h5");
    path_in(r, sizeof r, "other.h5");
    write_sample(p, 7, 5);
    sleep(1); /* a timestamp, if one were written, would now differ */
    write_sample(q, 7, 5);
    write_sample(r, 7, 6);
    assert_true(files_equal(p, q));
    assert_false(files_equal(p, r));
}

static void test_ckpt_truncated_file_refused(void **state)
{
    (void)state;
    char p[512];
    path_in(p, sizeof p, "trunc.h5");
    write_sample(p, 1, 2);
    long n = file_size(p);
    assert_true(n > 2048);
    long cuts[3] = {n - 1, n / 2, 100};
    for (int i = 0; i < 3; i++) {
        write_sample(p, 1, 2);
        assert_int_equal(truncate(p, cuts[i]), 0);
        Status st;
        st_clear(&st);
        CkptMeta m;
        assert_null(ckpt_open(p, &m, &st));
        assert_int_equal(st.code, ST_FORMAT);
        assert_non_null(strstr(st.msg, i < 2 ? "truncated" : "no metamorph seal"));
    }
}

static void flip_byte(const char *p, long at)
{
    FILE *f = fopen(p, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, at, SEEK_SET), 0);
    int c = fgetc(f);
    assert_int_equal(fseek(f, at, SEEK_SET), 0);
    fputc(c ^ 0x10, f);
    fclose(f);
}

static void test_ckpt_any_flipped_byte_refused(void **state)
{
    (void)state;
    char p[512];
    path_in(p, sizeof p, "flip.h5");
    write_sample(p, 1, 3);
    long n = file_size(p);
    Rng r;
    rng_stream(&r, 77, 0, 0, RNG_PURPOSE_TEST);
    /* Every byte of the seal and of the first KiB after it, then random
     * places up to the end. */
    for (int k = 0; k < 1536 + 200; k++) {
        long at = k < 1536 ? k : (long)rng_below(&r, n);
        flip_byte(p, at);
        Status st;
        st_clear(&st);
        CkptMeta m;
        CkptFile *f = ckpt_open(p, &m, &st);
        if (f)
            fprintf(stderr, "flipped byte %ld of %ld accepted\n", at, n);
        assert_null(f);
        assert_int_equal(st.code, ST_FORMAT);
        flip_byte(p, at); /* restore */
    }
    Status st;
    st_clear(&st);
    assert_int_equal(ckpt_verify(p, &st), 0);
}

static void test_ckpt_foreign_hdf5_refused(void **state)
{
    (void)state;
    char p[512];
    path_in(p, sizeof p, "foreign.h5");
    hid_t f = H5Fcreate(p, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t d[1] = {4};
    hid_t s = H5Screate_simple(1, d, NULL);
    double x[4] = {1, 2, 3, 4};
    hid_t ds = H5Dcreate2(f, "x", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x);
    H5Dclose(ds);
    H5Sclose(s);
    H5Fclose(f);
    Status st;
    st_clear(&st);
    CkptMeta m;
    assert_null(ckpt_open(p, &m, &st));
    assert_int_equal(st.code, ST_REFUSED);
    assert_non_null(strstr(st.msg, "another format"));
    /* Not HDF5 at all. */
    FILE *t = fopen(p, "w");
    fputs("hello\n", t);
    fclose(t);
    assert_null(ckpt_open(p, &m, &st));
    assert_int_equal(st.code, ST_FORMAT);
    path_in(p, sizeof p, "absent.h5");
    assert_null(ckpt_open(p, &m, &st));
    assert_int_equal(st.code, ST_IO);
}

/* Seals path again after an edit made through HDF5 (as ckpt_write_file
 * seals: the FNV-1a 64 of every byte after the user block). */
static void reseal(const char *path)
{
    FILE *f = fopen(path, "r+b");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    unsigned char *img = malloc((size_t)size);
    fseek(f, 0, SEEK_SET);
    assert_int_equal(fread(img, 1, (size_t)size, f), (size_t)size);
    uint64_t h = cfg_fnv1a(img + 512, (size_t)size - 512, CFG_FNV_OFFSET);
    char seal[512];
    memset(seal, 0, sizeof seal);
    snprintf(seal, sizeof seal, "metamorph-seal 1\nsize %llu\nfnv1a64 %016llx\n",
             (unsigned long long)size, (unsigned long long)h);
    fseek(f, 0, SEEK_SET);
    assert_int_equal(fwrite(seal, 1, sizeof seal, f), sizeof seal);
    fclose(f);
    free(img);
}

/* A sealed, intact checkpoint of another format version (an older
 * build's) is refused with one line naming both versions. */
static void test_ckpt_other_version_refused_naming_both(void **state)
{
    (void)state;
    char p[512];
    path_in(p, sizeof p, "old.h5");
    write_sample(p, 7, 3);
    hid_t f = H5Fopen(p, H5F_ACC_RDWR, H5P_DEFAULT);
    assert_true(f >= 0);
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    int64_t old = CKPT_FORMAT_VERSION - 1;
    assert_true(H5Awrite(a, H5T_NATIVE_INT64, &old) >= 0);
    H5Aclose(a);
    H5Fclose(f);
    reseal(p);
    Status st;
    st_clear(&st);
    CkptMeta m;
    assert_null(ckpt_open(p, &m, &st));
    assert_int_equal(st.code, ST_REFUSED);
    char want[128];
    snprintf(want, sizeof want, "checkpoint format version %d, this build reads version %d",
             CKPT_FORMAT_VERSION - 1, CKPT_FORMAT_VERSION);
    assert_non_null(strstr(st.msg, want));
    assert_non_null(strstr(st.msg, p));
    assert_null(strchr(st.msg, '\n'));
}

static void test_ckpt_rotation_keeps_previous(void **state)
{
    (void)state;
    char cur[512], prev[512], tmp[512], ref1[512], ref2[512];
    path_in(cur, sizeof cur, CKPT_FILE);
    path_in(prev, sizeof prev, CKPT_PREV_FILE);
    path_in(tmp, sizeof tmp, CKPT_TMP_FILE);
    path_in(ref1, sizeof ref1, "ref1.h5");
    path_in(ref2, sizeof ref2, "ref2.h5");
    write_sample(ref1, 1, 8);
    write_sample(ref2, 2, 9);
    for (int gen = 1; gen <= 2; gen++) {
        Bundle a, b;
        sample_bundles(&a, &b, (uint64_t)(7 + gen));
        CkptMeta m = sample_meta(gen);
        CkptGroup groups[2] = {{"alpha", &a}, {"beta", &b}};
        Status st;
        st_clear(&st);
        assert_int_equal(ckpt_write(g_dir, &m, groups, 2, &st), 0);
        bundle_free(&a);
        bundle_free(&b);
        if (gen == 1)
            assert_int_equal(access(prev, F_OK), -1);
    }
    assert_true(files_equal(cur, ref2));
    assert_true(files_equal(prev, ref1));
    assert_int_equal(access(tmp, F_OK), -1);
    /* Writing into a folder that does not exist fails with one line and
     * leaves nothing. */
    Bundle a, b;
    sample_bundles(&a, &b, 1);
    CkptMeta m = sample_meta(3);
    CkptGroup groups[2] = {{"alpha", &a}, {"beta", &b}};
    Status st;
    st_clear(&st);
    assert_int_equal(ckpt_write("/nonexistent/dir", &m, groups, 2, &st), ST_IO);
    assert_non_null(strstr(st.msg, "/nonexistent/dir/checkpoint.h5.tmp"));
    bundle_free(&a);
    bundle_free(&b);
}

/* The next checkpoint cannot be written (RLIMIT_FSIZE below its size,
 * SIGXFSZ ignored: write(2) fails with EFBIG, as with ENOSPC on a full
 * disk): one line naming the temporary file and the reason, no temporary
 * file, checkpoint.h5 and checkpoint.prev.h5 as they were; with room
 * again the same call succeeds. HDF5 stays usable, and the program must
 * exit cleanly: a failed H5Fclose used to leave a dangling file id that
 * HDF5's exit handler closed again (SIGSEGV after main returned, which
 * tests/run.sh counts as a failure). */
static int write_gen(int64_t gen, uint64_t seed, Status *st)
{
    Bundle a, b;
    sample_bundles(&a, &b, seed);
    CkptMeta m = sample_meta(gen);
    CkptGroup groups[2] = {{"alpha", &a}, {"beta", &b}};
    st_clear(st);
    int rc = ckpt_write(g_dir, &m, groups, 2, st);
    bundle_free(&a);
    bundle_free(&b);
    return rc;
}

static void test_ckpt_write_error_keeps_both_checkpoints(void **state)
{
    (void)state;
    char cur[512], prev[512], tmp[512], prev_tmp[600], keep1[512], keep2[512], keep3[512];
    path_in(cur, sizeof cur, CKPT_FILE);
    path_in(prev, sizeof prev, CKPT_PREV_FILE);
    path_in(tmp, sizeof tmp, CKPT_TMP_FILE);
    snprintf(prev_tmp, sizeof prev_tmp, "%s.tmp", prev);
    path_in(keep1, sizeof keep1, "keep1.h5");
    path_in(keep2, sizeof keep2, "keep2.h5");
    path_in(keep3, sizeof keep3, "keep3.h5");
    write_sample(keep1, 1, 21); /* the same data give the same bytes */
    write_sample(keep2, 2, 22);
    write_sample(keep3, 3, 23);
    unlink(cur), unlink(prev);
    Status st;
    assert_int_equal(write_gen(1, 21, &st), 0);
    assert_int_equal(write_gen(2, 22, &st), 0);

    void (*old)(int) = signal(SIGXFSZ, SIG_IGN);
    struct rlimit lim, small;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &lim), 0);
    small = lim;
    small.rlim_cur = (rlim_t)file_size(keep3) / 2;
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    int rc = write_gen(3, 23, &st);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    signal(SIGXFSZ, old);

    assert_int_equal(rc, ST_IO);
    char want[700];
    snprintf(want, sizeof want, "%s: cannot write: File too large", tmp);
    assert_string_equal(st.msg, want);
    assert_int_equal(access(tmp, F_OK), -1);
    assert_int_equal(access(prev_tmp, F_OK), -1);
    assert_true(files_equal(cur, keep2));
    assert_true(files_equal(prev, keep1));
    /* room again: the same write goes through, and rotates */
    assert_int_equal(write_gen(3, 23, &st), 0);
    assert_true(files_equal(cur, keep3));
    assert_true(files_equal(prev, keep2));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ckpt_round_trip_every_type),
        cmocka_unit_test(test_ckpt_identical_data_gives_identical_bytes),
        cmocka_unit_test(test_ckpt_truncated_file_refused),
        cmocka_unit_test(test_ckpt_any_flipped_byte_refused),
        cmocka_unit_test(test_ckpt_foreign_hdf5_refused),
        cmocka_unit_test(test_ckpt_other_version_refused_naming_both),
        cmocka_unit_test(test_ckpt_rotation_keeps_previous),
        cmocka_unit_test(test_ckpt_write_error_keeps_both_checkpoints),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
