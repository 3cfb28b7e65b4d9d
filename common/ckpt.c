/* SPDX-License-Identifier: GPL-3.0-or-later */
/* ckpt.c - sealed, byte-reproducible HDF5 checkpoints (see ckpt.h). */
#include "ckpt.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "config.h"
#include "schema.h"

#define SEAL_SIZE 512
#define SEAL_MAGIC "metamorph-seal 1\n"
#define CHUNK_MIN 256     /* arrays this long or longer are chunked + deflated */
#define CHUNK_ELEMS 16384 /* elements per chunk */
#define ATTR_MAX 60000    /* compact attribute storage holds 64 KiB */

struct CkptFile {
    hid_t file;
    char path[4096];
};

static void quiet_hdf5(void) { H5Eset_auto2(H5E_DEFAULT, NULL, NULL); }

/* ---- writing ------------------------------------------------------- */

static hid_t mem_type(BundleType t)
{
    switch (t) {
    case BUNDLE_I64: return H5T_NATIVE_INT64;
    case BUNDLE_U64: return H5T_NATIVE_UINT64;
    case BUNDLE_F64: return H5T_NATIVE_DOUBLE;
    default: return H5T_NATIVE_UINT8;
    }
}

static hid_t file_type(BundleType t)
{
    switch (t) {
    case BUNDLE_I64: return H5T_STD_I64LE;
    case BUNDLE_U64: return H5T_STD_U64LE;
    case BUNDLE_F64: return H5T_IEEE_F64LE;
    default: return H5T_STD_U8LE;
    }
}

static int put_str_attr(hid_t loc, const char *name, const char *value, const char *path,
                        Status *st)
{
    const char *v = value ? value : "";
    size_t len = strlen(v);
    if (len > ATTR_MAX)
        return st_fail(st, ST_INVALID, "%s: attribute %s is %zu bytes (limit %d)", path, name, len,
                       ATTR_MAX);
    hid_t tid = H5Tcopy(H5T_C_S1);
    H5Tset_size(tid, len + 1);
    H5Tset_strpad(tid, H5T_STR_NULLTERM);
    hid_t sid = H5Screate(H5S_SCALAR);
    hid_t aid = H5Acreate2(loc, name, tid, sid, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = aid < 0 ? -1 : H5Awrite(aid, tid, v);
    if (aid >= 0)
        H5Aclose(aid);
    H5Sclose(sid);
    H5Tclose(tid);
    return e < 0 ? st_fail(st, ST_IO, "%s: cannot write attribute %s", path, name) : 0;
}

static int put_i64_attr(hid_t loc, const char *name, int64_t value, const char *path, Status *st)
{
    hid_t sid = H5Screate(H5S_SCALAR);
    hid_t aid = H5Acreate2(loc, name, H5T_STD_I64LE, sid, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = aid < 0 ? -1 : H5Awrite(aid, H5T_NATIVE_INT64, &value);
    if (aid >= 0)
        H5Aclose(aid);
    H5Sclose(sid);
    return e < 0 ? st_fail(st, ST_IO, "%s: cannot write attribute %s", path, name) : 0;
}

/* Opens loc/name as a group, creating it (timestamps off) when absent. */
static hid_t open_or_make_group(hid_t loc, const char *name, hid_t gcpl)
{
    if (H5Lexists(loc, name, H5P_DEFAULT) > 0)
        return H5Gopen2(loc, name, H5P_DEFAULT);
    return H5Gcreate2(loc, name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
}

static int put_array(hid_t group, const BundleArray *a, hid_t gcpl, const char *path,
                     const char *gpath, Status *st)
{
    /* "a/b/c": walk or create a and b, then the dataset c. */
    char name[BUNDLE_NAME_MAX];
    snprintf(name, sizeof name, "%s", a->name);
    hid_t loc = H5Gopen2(group, ".", H5P_DEFAULT);
    char *part = name, *slash;
    while ((slash = strchr(part, '/'))) {
        *slash = 0;
        hid_t sub = open_or_make_group(loc, part, gcpl);
        H5Gclose(loc);
        if (sub < 0)
            return st_fail(st, ST_IO, "%s: cannot create group %s/%s", path, gpath, a->name);
        loc = sub;
        part = slash + 1;
    }
    /* a 2-D array (rows x cols, row-major) is a 2-D dataset, chunked by
       whole rows */
    int rank = a->cols ? 2 : 1;
    hsize_t cols = a->cols ? (hsize_t)a->cols : 1, rows = (hsize_t)a->n / cols;
    hsize_t dims[2] = {rows, cols};
    if (rank == 1)
        dims[0] = (hsize_t)a->n;
    hid_t sid = H5Screate_simple(rank, dims, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    if (a->n >= CHUNK_MIN) {
        hsize_t per = CHUNK_ELEMS / cols > 0 ? CHUNK_ELEMS / cols : 1;
        hsize_t chunk[2] = {rows < per ? rows : per, cols};
        if (rank == 1)
            chunk[0] = a->n < CHUNK_ELEMS ? (hsize_t)a->n : CHUNK_ELEMS;
        H5Pset_chunk(dcpl, rank, chunk);
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 6);
    }
    hid_t did = H5Dcreate2(loc, part, file_type(a->type), sid, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    herr_t e = did < 0 ? -1 : 0;
    if (did >= 0 && a->n)
        e = H5Dwrite(did, mem_type(a->type), H5S_ALL, H5S_ALL, H5P_DEFAULT, a->data);
    if (did >= 0)
        H5Dclose(did);
    H5Pclose(dcpl);
    H5Sclose(sid);
    H5Gclose(loc);
    return e < 0 ? st_fail(st, ST_IO, "%s: cannot write dataset %s/%s", path, gpath, a->name) : 0;
}

/* Seals a whole file's bytes: FNV-1a 64 of bytes [SEAL_SIZE, size) into
 * the user block (the first SEAL_SIZE bytes). */
static void seal_image(unsigned char *img, size_t size)
{
    uint64_t h = cfg_fnv1a(img + SEAL_SIZE, size - SEAL_SIZE, CFG_FNV_OFFSET);
    char seal[SEAL_SIZE];
    memset(seal, 0, sizeof seal);
    snprintf(seal, sizeof seal, "%ssize %llu\nfnv1a64 %016llx\n", SEAL_MAGIC,
             (unsigned long long)size, (unsigned long long)h);
    memcpy(img, seal, SEAL_SIZE);
}

/* Writes img to path (created or truncated) and fsyncs it. Any failure
 * (ENOSPC, EIO, EDQUOT...) is one line with the reason; the caller
 * removes the partial file. */
static int write_image(const char *path, const unsigned char *img, size_t size, Status *st)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        return st_fail(st, ST_IO, "%s: cannot create: %s", path, strerror(errno));
    size_t done = 0;
    while (done < size) {
        ssize_t w = write(fd, img + done, size - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = EIO;
            break;
        }
        done += (size_t)w;
    }
    int e = done < size ? errno : fsync(fd) != 0 ? errno : 0;
    if (close(fd) != 0 && !e)
        e = errno;
    return e ? st_fail(st, ST_IO, "%s: cannot write: %s", path, strerror(e)) : 0;
}

int ckpt_write_file(const char *path, const CkptMeta *m, const CkptGroup *groups, int n_groups,
                    Status *st)
{
    quiet_hdf5();
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_userblock(fcpl, SEAL_SIZE);
    H5Pset_obj_track_times(fcpl, 0);
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(gcpl, 0);
    /* The file is built in memory (core driver, no backing store) and
     * written by write_image: HDF5 itself never writes to disk. Through
     * HDF5's own I/O a full disk first shows in H5Fclose's flush, and a
     * failed H5Fclose (HDF5 1.10) frees the file but leaves its id
     * registered, so the library's exit handler closes it again and the
     * process dies (SIGSEGV in H5F__close_cb). write(2) reports errno. */
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fapl_core(fapl, (size_t)1 << 20, 0);
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, fapl);
    unsigned char *img = NULL;
    ssize_t size = -1;
    int rc = 0;
    if (f < 0) {
        rc = st_fail(st, ST_IO, "%s: cannot create HDF5 file", path);
        goto done;
    }
    if ((rc = put_str_attr(f, SCHEMA_ATTR_FORMAT, CKPT_FORMAT, path, st)) ||
        (rc = put_i64_attr(f, SCHEMA_ATTR_FORMAT_VERSION, CKPT_FORMAT_VERSION, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_CONFIG_HASH, m->config_hash, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_CONFIG_TEXT, m->config_text, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_CONFIG_RESOLVED, m->config_resolved, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_GIT_REV, m->git_rev, path, st)) ||
        (rc = put_i64_attr(f, SCHEMA_ATTR_GENERATION, m->generation, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_SCENARIO, m->scenario, path, st)) ||
        (rc = put_str_attr(f, SCHEMA_ATTR_STAGES, m->stages, path, st)))
        goto done;
    for (int g = 0; g < n_groups && !rc; g++) {
        hid_t gid = open_or_make_group(f, groups[g].path, gcpl);
        if (gid < 0) {
            rc = st_fail(st, ST_IO, "%s: cannot create group %s", path, groups[g].path);
            break;
        }
        for (int i = 0; i < groups[g].b->count && !rc; i++)
            rc = put_array(gid, &groups[g].b->arr[i], gcpl, path, groups[g].path, st);
        H5Gclose(gid);
    }
    /* the image starts at the superblock: the user block goes before it */
    if (!rc && (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0 || (size = H5Fget_file_image(f, NULL, 0)) <= 0))
        rc = st_fail(st, ST_IO, "%s: cannot build the HDF5 file image", path);
    if (!rc && !(img = calloc(1, SEAL_SIZE + (size_t)size)))
        rc = st_fail(st, ST_NOMEM, "%s: out of memory for a %lld-byte file", path, (long long)size);
    if (!rc && H5Fget_file_image(f, img + SEAL_SIZE, (size_t)size) != size)
        rc = st_fail(st, ST_IO, "%s: cannot build the HDF5 file image", path);
done:
    /* in memory: closing cannot meet a disk error */
    if (f >= 0 && H5Fclose(f) < 0 && !rc)
        rc = st_fail(st, ST_IO, "%s: cannot close HDF5 file", path);
    H5Pclose(fapl);
    H5Pclose(gcpl);
    H5Pclose(fcpl);
    if (!rc) {
        seal_image(img, SEAL_SIZE + (size_t)size);
        rc = write_image(path, img, SEAL_SIZE + (size_t)size, st);
    }
    free(img);
    return rc;
}

static int sync_dir(const char *dir, Status *st)
{
    int fd = open(dir, O_RDONLY);
    if (fd < 0)
        return st_fail(st, ST_IO, "%s: cannot open folder to sync: %s", dir, strerror(errno));
    int e = fsync(fd);
    close(fd);
    return e ? st_fail(st, ST_IO, "%s: cannot sync folder: %s", dir, strerror(errno)) : 0;
}

/* Copies src to dst (when hard links are not available), fsynced. */
static int copy_file(const char *src, const char *dst, Status *st)
{
    int in = open(src, O_RDONLY), out = -1;
    if (in < 0)
        return st_fail(st, ST_IO, "%s: cannot open: %s", src, strerror(errno));
    out = open(dst, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0) {
        close(in);
        return st_fail(st, ST_IO, "%s: cannot create: %s", dst, strerror(errno));
    }
    char buf[65536];
    ssize_t r;
    int rc = 0;
    while ((r = read(in, buf, sizeof buf)) > 0)
        if (write(out, buf, (size_t)r) != r) {
            r = -1;
            break;
        }
    if (r < 0 || fsync(out) != 0)
        rc = st_fail(st, ST_IO, "%s: cannot copy to %s: %s", src, dst, strerror(errno));
    close(in);
    close(out);
    return rc;
}

int ckpt_write(const char *dir, const CkptMeta *meta, const CkptGroup *groups, int n_groups,
               Status *st)
{
    char cur[4200], prev[4200], tmp[4200], prev_tmp[4300];
    snprintf(cur, sizeof cur, "%s/%s", dir, CKPT_FILE);
    snprintf(prev, sizeof prev, "%s/%s", dir, CKPT_PREV_FILE);
    snprintf(tmp, sizeof tmp, "%s/%s", dir, CKPT_TMP_FILE);
    snprintf(prev_tmp, sizeof prev_tmp, "%s.tmp", prev);
    /* Any failure leaves checkpoint.h5 and checkpoint.prev.h5 as they were
       (or .prev as a link to the current one) and no temporary file. */
    int rc = ckpt_write_file(tmp, meta, groups, n_groups, st);
    struct stat sb;
    if (!rc && stat(cur, &sb) == 0) {
        unlink(prev_tmp);
        if (link(cur, prev_tmp) != 0)
            rc = copy_file(cur, prev_tmp, st);
        if (!rc && rename(prev_tmp, prev) != 0)
            rc = st_fail(st, ST_IO, "%s: cannot rename to %s: %s", prev_tmp, prev, strerror(errno));
        if (rc)
            unlink(prev_tmp);
    }
    if (!rc && rename(tmp, cur) != 0)
        rc = st_fail(st, ST_IO, "%s: cannot rename to %s: %s", tmp, cur, strerror(errno));
    if (rc) {
        unlink(tmp);
        return rc;
    }
    return sync_dir(dir, st);
}

/* ---- reading ------------------------------------------------------- */

int ckpt_verify(const char *path, Status *st)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return st_fail(st, ST_IO, "%s: cannot open: %s", path, strerror(errno));
    char seal[SEAL_SIZE + 1];
    ssize_t r = read(fd, seal, SEAL_SIZE);
    seal[r > 0 ? r : 0] = 0;
    unsigned long long size = 0, want = 0;
    if (r != SEAL_SIZE || strncmp(seal, SEAL_MAGIC, strlen(SEAL_MAGIC)) != 0 ||
        sscanf(seal + strlen(SEAL_MAGIC), "size %llu\nfnv1a64 %llx", &size, &want) != 2) {
        close(fd);
        return st_fail(st, ST_FORMAT, "%s: no metamorph seal in the first %d bytes (not a "
                       "metamorph checkpoint, or its start is damaged)", path, SEAL_SIZE);
    }
    char again[SEAL_SIZE];
    memset(again, 0, sizeof again);
    snprintf(again, sizeof again, "%ssize %llu\nfnv1a64 %016llx\n", SEAL_MAGIC, size, want);
    if (memcmp(again, seal, SEAL_SIZE) != 0) {
        close(fd);
        return st_fail(st, ST_FORMAT, "%s: corrupt: the seal (first %d bytes) is damaged", path,
                       SEAL_SIZE);
    }
    uint64_t h = CFG_FNV_OFFSET, have = SEAL_SIZE;
    unsigned char buf[65536];
    while ((r = read(fd, buf, sizeof buf)) > 0) {
        h = cfg_fnv1a(buf, (size_t)r, h);
        have += (uint64_t)r;
    }
    close(fd);
    if (r < 0)
        return st_fail(st, ST_IO, "%s: read error: %s", path, strerror(errno));
    if (have != size)
        return st_fail(st, ST_FORMAT, "%s: truncated or extended: %llu bytes, the seal says %llu",
                       path, (unsigned long long)have, size);
    if (h != want)
        return st_fail(st, ST_FORMAT, "%s: corrupt: checksum %016llx, the seal says %016llx", path,
                       (unsigned long long)h, want);
    return 0;
}

static int get_str_attr(hid_t loc, const char *name, char **out, const char *path, Status *st)
{
    *out = NULL;
    if (H5Aexists(loc, name) <= 0)
        return st_fail(st, ST_FORMAT, "%s: attribute %s is missing", path, name);
    hid_t aid = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t ft = aid < 0 ? -1 : H5Aget_type(aid);
    int rc = 0;
    if (ft < 0 || H5Tget_class(ft) != H5T_STRING) {
        rc = st_fail(st, ST_FORMAT, "%s: attribute %s: expected a string", path, name);
    } else if (H5Tis_variable_str(ft) > 0) {
        char *v = NULL;
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, H5T_VARIABLE);
        H5Tset_cset(mt, H5Tget_cset(ft)); /* h5py writes UTF-8; HDF5 does not convert */
        if (H5Aread(aid, mt, &v) < 0 || !v)
            rc = st_fail(st, ST_FORMAT, "%s: attribute %s: unreadable", path, name);
        else if (!(*out = strdup(v)))
            rc = st_fail(st, ST_NOMEM, "%s: out of memory", path);
        if (v)
            H5free_memory(v);
        H5Tclose(mt);
    } else {
        size_t n = H5Tget_size(ft);
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, n + 1);
        H5Tset_strpad(mt, H5T_STR_NULLTERM);
        H5Tset_cset(mt, H5Tget_cset(ft));
        char *v = calloc(n + 2, 1);
        if (!v)
            rc = st_fail(st, ST_NOMEM, "%s: out of memory", path);
        else if (H5Aread(aid, mt, v) < 0)
            rc = st_fail(st, ST_FORMAT, "%s: attribute %s: unreadable", path, name);
        if (rc)
            free(v);
        else
            *out = v;
        H5Tclose(mt);
    }
    if (ft >= 0)
        H5Tclose(ft);
    if (aid >= 0)
        H5Aclose(aid);
    return rc;
}

static int get_i64_attr(hid_t loc, const char *name, int64_t *out, const char *path, Status *st)
{
    if (H5Aexists(loc, name) <= 0)
        return st_fail(st, ST_FORMAT, "%s: attribute %s is missing", path, name);
    hid_t aid = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t ft = aid < 0 ? -1 : H5Aget_type(aid);
    int ok = ft >= 0 && H5Tget_class(ft) == H5T_INTEGER &&
             H5Aread(aid, H5T_NATIVE_INT64, out) >= 0;
    if (ft >= 0)
        H5Tclose(ft);
    if (aid >= 0)
        H5Aclose(aid);
    return ok ? 0 : st_fail(st, ST_FORMAT, "%s: attribute %s: expected an integer", path, name);
}

void ckpt_meta_free(CkptMeta *m)
{
    if (!m)
        return;
    free(m->format);
    free(m->config_hash);
    free(m->config_text);
    free(m->config_resolved);
    free(m->git_rev);
    free(m->scenario);
    free(m->stages);
    memset(m, 0, sizeof *m);
}

void ckpt_close(CkptFile *f)
{
    if (!f)
        return;
    if (f->file >= 0)
        H5Fclose(f->file);
    free(f);
}

static int has_magic(const char *path)
{
    char head[sizeof SEAL_MAGIC] = "";
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(head, 1, strlen(SEAL_MAGIC), f) : 0;
    if (f)
        fclose(f);
    return n == strlen(SEAL_MAGIC) && memcmp(head, SEAL_MAGIC, n) == 0;
}

CkptFile *ckpt_open(const char *path, CkptMeta *m, Status *st)
{
    memset(m, 0, sizeof *m);
    quiet_hdf5();
    int rc = ckpt_verify(path, st);
    if (rc == ST_FORMAT && !has_magic(path)) {
        /* No seal at all: an HDF5 file HDF5 can open and whose format is
         * not ours is someone else's file, refused as such; anything else
         * stays "damaged". */
        hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
        char *fmt = NULL;
        if (f >= 0 && H5Aexists(f, SCHEMA_ATTR_FORMAT) > 0)
            get_str_attr(f, SCHEMA_ATTR_FORMAT, &fmt, path, NULL);
        if (f >= 0 && (!fmt || strcmp(fmt, CKPT_FORMAT) != 0))
            st_fail(st, ST_REFUSED, "%s: an HDF5 file of another format (format '%s', expected '%s')",
                    path, fmt ? fmt : "(none)", CKPT_FORMAT);
        if (f >= 0)
            H5Fclose(f);
        free(fmt);
        return NULL;
    }
    if (rc)
        return NULL;
    CkptFile *cf = calloc(1, sizeof *cf);
    if (!cf) {
        st_fail(st, ST_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    snprintf(cf->path, sizeof cf->path, "%s", path);
    cf->file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (cf->file < 0) {
        st_fail(st, ST_FORMAT, "%s: sealed but HDF5 cannot open it", path);
        goto fail;
    }
    if (get_str_attr(cf->file, SCHEMA_ATTR_FORMAT, &m->format, path, st) ||
        get_i64_attr(cf->file, SCHEMA_ATTR_FORMAT_VERSION, &m->format_version, path, st))
        goto fail;
    if (strcmp(m->format, CKPT_FORMAT) != 0) {
        st_fail(st, ST_REFUSED, "%s: format '%s', expected '%s'", path, m->format, CKPT_FORMAT);
        goto fail;
    }
    if (m->format_version != CKPT_FORMAT_VERSION) {
        st_fail(st, ST_REFUSED, "%s: checkpoint format version %lld, this build reads version %d "
                "(written by %s metamorph: open it with the build that wrote it)", path,
                (long long)m->format_version, CKPT_FORMAT_VERSION,
                m->format_version < CKPT_FORMAT_VERSION ? "an older" : "a newer");
        goto fail;
    }
    if (get_str_attr(cf->file, SCHEMA_ATTR_CONFIG_HASH, &m->config_hash, path, st) ||
        get_str_attr(cf->file, SCHEMA_ATTR_CONFIG_TEXT, &m->config_text, path, st) ||
        get_str_attr(cf->file, SCHEMA_ATTR_CONFIG_RESOLVED, &m->config_resolved, path, st) ||
        get_str_attr(cf->file, SCHEMA_ATTR_GIT_REV, &m->git_rev, path, st) ||
        get_i64_attr(cf->file, SCHEMA_ATTR_GENERATION, &m->generation, path, st) ||
        get_str_attr(cf->file, SCHEMA_ATTR_SCENARIO, &m->scenario, path, st) ||
        get_str_attr(cf->file, SCHEMA_ATTR_STAGES, &m->stages, path, st))
        goto fail;
    return cf;
fail:
    ckpt_meta_free(m);
    ckpt_close(cf);
    return NULL;
}

typedef struct ReadCtx {
    CkptFile *f;
    Bundle *out;
    const char *prefix; /* relative to the group being read, "" at its top */
    const char *group;
    Status *st;
    int rc;
} ReadCtx;

static int read_dataset(ReadCtx *c, hid_t did, const char *rel)
{
    hid_t sid = H5Dget_space(did), ft = H5Dget_type(did);
    hsize_t dims[2] = {0, 0};
    int nd = sid >= 0 ? H5Sget_simple_extent_ndims(sid) : -1;
    BundleType bt = BUNDLE_U8;
    int ok = nd == 1 || nd == 2;
    if (ok) {
        H5Sget_simple_extent_dims(sid, dims, NULL);
        H5T_class_t cls = H5Tget_class(ft);
        size_t sz = H5Tget_size(ft);
        if (cls == H5T_FLOAT && sz == 8)
            bt = BUNDLE_F64;
        else if (cls == H5T_INTEGER && sz == 8)
            bt = H5Tget_sign(ft) == H5T_SGN_NONE ? BUNDLE_U64 : BUNDLE_I64;
        else if (cls == H5T_INTEGER && sz == 1 && H5Tget_sign(ft) == H5T_SGN_NONE)
            bt = BUNDLE_U8;
        else
            ok = 0;
    }
    if (sid >= 0)
        H5Sclose(sid);
    if (ft >= 0)
        H5Tclose(ft);
    if (!ok)
        return st_fail(c->st, ST_FORMAT, "%s: dataset %s/%s: expected a 1-D or 2-D array of "
                       "int64, uint64, float64 or uint8", c->f->path, c->group, rel);
    size_t cols = nd == 2 ? (size_t)dims[1] : 0;
    if (nd == 2 && (cols == 0 || dims[0] > SIZE_MAX / cols))
        return st_fail(c->st, ST_FORMAT, "%s: dataset %s/%s: a 2-D array of %llu x %llu", c->f->path,
                       c->group, rel, (unsigned long long)dims[0], (unsigned long long)dims[1]);
    size_t n = (size_t)dims[0] * (cols ? cols : 1);
    void *buf = malloc(n ? n * bundle_elem_size(bt) : 1);
    if (!buf)
        return st_fail(c->st, ST_NOMEM, "%s: out of memory for %s/%s", c->f->path, c->group, rel);
    int rc = 0;
    if (n && H5Dread(did, mem_type(bt), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        rc = st_fail(c->st, ST_FORMAT, "%s: dataset %s/%s: unreadable", c->f->path, c->group, rel);
    else if (cols ? bundle_put_rows(c->out, rel, bt, buf, n / cols, cols) != 0
                  : bundle_put(c->out, rel, bt, buf, n) != 0)
        rc = st_fail(c->st, ST_FORMAT, "%s: group %s: too many datasets or name %s too long",
                     c->f->path, c->group, rel);
    free(buf);
    return rc;
}

static herr_t visit(hid_t loc, const char *name, const H5L_info_t *info, void *data);

static int read_tree(ReadCtx *c, hid_t gid)
{
    hsize_t idx = 0;
    H5Literate(gid, H5_INDEX_NAME, H5_ITER_INC, &idx, visit, c);
    return c->rc;
}

static herr_t visit(hid_t loc, const char *name, const H5L_info_t *info, void *data)
{
    (void)info;
    ReadCtx *c = data;
    char rel[2 * BUNDLE_NAME_MAX];
    snprintf(rel, sizeof rel, "%s%s%s", c->prefix, c->prefix[0] ? "/" : "", name);
    hid_t o = H5Oopen(loc, name, H5P_DEFAULT);
    if (o < 0) {
        c->rc = st_fail(c->st, ST_FORMAT, "%s: %s/%s: unreadable object", c->f->path, c->group, rel);
        return -1;
    }
    H5I_type_t t = H5Iget_type(o);
    if (t == H5I_GROUP) {
        const char *old = c->prefix;
        c->prefix = rel;
        read_tree(c, o);
        c->prefix = old;
    } else if (t == H5I_DATASET) {
        c->rc = read_dataset(c, o, rel);
    }
    H5Oclose(o);
    return c->rc ? -1 : 0;
}

int ckpt_read_group(CkptFile *f, const char *group, Bundle *out, Status *st)
{
    if (H5Lexists(f->file, group, H5P_DEFAULT) <= 0)
        return st_fail(st, ST_FORMAT, "%s: group /%s is missing", f->path, group);
    hid_t gid = H5Gopen2(f->file, group, H5P_DEFAULT);
    if (gid < 0)
        return st_fail(st, ST_FORMAT, "%s: group /%s: unreadable", f->path, group);
    ReadCtx c = {f, out, "", group, st, 0};
    int rc = read_tree(&c, gid);
    H5Gclose(gid);
    return rc;
}
