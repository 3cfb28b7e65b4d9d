/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_video.c - larva.mp4, adult.mp4 and gait.gif through ffmpeg
 * (render_video.h). */
#include "render/render_video.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

#define VPATH 4096 /* as RENDER_PATH_MAX */

int render_video_interval_ms(double frame_dt)
{
    double ms = 1000.0 * frame_dt;
    if (!(ms >= 1.0))
        return 1;
    return ms > 1e6 ? 1000000 : (int)lround(ms);
}

void render_video_gif_pick(const RenderClip *c, int *step, int *count)
{
    int ms = render_video_interval_ms(c->frame_dt);
    long s = lround(1000.0 / ((double)RENDER_GIF_FPS * ms));
    *step = s < 1 ? 1 : (int)s;
    int n = c->frames > 0 ? (c->frames + *step - 1) / *step : 0;
    *count = n < RENDER_GIF_FRAMES ? n : RENDER_GIF_FRAMES;
}

static void note_set(char *note, size_t size, const char *fmt, ...)
{
    if (note[0]) /* the first reason is the one worth a line */
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(note, size, fmt, ap);
    va_end(ap);
}

/* The first executable NAME in $PATH (an empty entry is the current
 * folder, as for execvp) into out; 0 when found, -1 otherwise. */
static int find_on_path(const char *name, char *out, size_t size)
{
    const char *path = getenv("PATH");
    if (!path)
        path = "/usr/bin:/bin";
    for (const char *p = path;;) {
        const char *end = strchr(p, ':');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        int n = len ? snprintf(out, size, "%.*s/%s", (int)len, p, name) : snprintf(out, size, "%s", name);
        struct stat sb;
        if (n > 0 && (size_t)n < size && stat(out, &sb) == 0 && S_ISREG(sb.st_mode) &&
            access(out, X_OK) == 0)
            return 0;
        if (!end)
            return -1;
        p = end + 1;
    }
}

/* Last non-empty line of f (ffmpeg's reason), at most size - 1 chars. */
static void last_line(FILE *f, char *out, size_t size)
{
    char line[512];
    out[0] = '\0';
    rewind(f);
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0]) {
            size_t n = strlen(line) < size - 1 ? strlen(line) : size - 1;
            memcpy(out, line, n);
            out[n] = '\0';
        }
    }
}

/* Runs ffmpeg with argv (argv[0] unused, replaced by the path), stdin and
 * stdout on /dev/null, stderr kept; its output file tmp becomes final.
 * 0 on success; otherwise tmp is removed and note says why. */
static int run_ffmpeg(const char *ffmpeg, char **argv, const char *tmp, const char *final,
                      char *note, size_t note_size)
{
    FILE *err = tmpfile();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    if (err)
        posix_spawn_file_actions_adddup2(&fa, fileno(err), 2);
    argv[0] = (char *)ffmpeg;
    unlink(tmp);
    pid_t pid;
    int rc = posix_spawn(&pid, ffmpeg, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    int status = 0;
    if (rc == 0) {
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
            ;
    }
    char why[256] = "";
    if (rc != 0)
        snprintf(why, sizeof why, "cannot start %s: %s", ffmpeg, strerror(rc));
    else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char msg[200] = "";
        if (err)
            last_line(err, msg, sizeof msg);
        if (WIFEXITED(status))
            snprintf(why, sizeof why, "exit %d%s%s", WEXITSTATUS(status), msg[0] ? ": " : "", msg);
        else
            snprintf(why, sizeof why, "killed by signal %d", WTERMSIG(status));
    } else if (rename(tmp, final) != 0)
        snprintf(why, sizeof why, "cannot rename %s: %s", tmp, strerror(errno));
    if (err)
        fclose(err);
    if (!why[0])
        return 0;
    unlink(tmp);
    note_set(note, note_size, "render: ffmpeg failed for %s (%s); the frames are kept", final, why);
    return -1;
}

static int mp4_of_clip(const char *ffmpeg, const char *dir, const RenderClip *c, RenderVideo *v,
                       char *note, size_t note_size)
{
    char in[VPATH], tmp[VPATH], out[VPATH], rate[32], nframes[16];
    snprintf(in, sizeof in, "%s/frames/%s_%%04d.png", dir, c->name);
    snprintf(tmp, sizeof tmp, "%s/%s.mp4.tmp", dir, c->name);
    snprintf(out, sizeof out, "%s/%s.mp4", dir, c->name);
    int ms = render_video_interval_ms(c->frame_dt);
    snprintf(rate, sizeof rate, "1000/%d", ms);
    /* -frames:v: exactly this render's frames, even when an older render
       left more numbered frames in the folder */
    snprintf(nframes, sizeof nframes, "%d", c->frames);
    char *argv[] = {NULL, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                    "-framerate", rate, "-start_number", "0", "-i", in, "-frames:v", nframes,
                    "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt",
                    "yuv420p", "-fflags", "+bitexact", "-flags:v", "+bitexact", "-movflags",
                    "+faststart", "-f", "mp4", tmp, NULL};
    if (run_ffmpeg(ffmpeg, argv, tmp, out, note, note_size))
        return -1;
    memset(v, 0, sizeof *v);
    snprintf(v->name, sizeof v->name, "%s.mp4", c->name);
    v->frames = c->frames;
    v->interval_ms = ms;
    v->width = (c->width + 1) / 2 * 2;
    v->height = (c->height + 1) / 2 * 2;
    return 0;
}

/* gait.gif: the picked frames of every clip, in order, linked as
 * DIR/.gait-gif-XXXXXX/0000.png .. (ffmpeg's image sequence wants one
 * numbered series), encoded, and the links removed. */
static int gif_of_clips(const char *ffmpeg, const char *dir, const RenderClip *clips, int n_clips,
                        RenderVideo *v, char *note, size_t note_size)
{
    char links[VPATH], link[VPATH], target[VPATH];
    snprintf(links, sizeof links, "%s/.gait-gif-XXXXXX", dir);
    if (!mkdtemp(links)) {
        note_set(note, note_size, "render: %s/gait.gif: cannot create a folder in %s: %s", dir, dir,
                 strerror(errno));
        return -1;
    }
    memset(v, 0, sizeof *v);
    int total = 0, rc = 0;
    for (int k = 0; k < n_clips && !rc; k++) {
        int step, count;
        render_video_gif_pick(&clips[k], &step, &count);
        int last = clips[k].frames - 1;
        for (int i = count - 1; i >= 0 && !rc; i--) {
            snprintf(target, sizeof target, "../frames/%s_%04d.png", clips[k].name, last - i * step);
            if (snprintf(link, sizeof link, "%s/%04d.png", links, total) >= (int)sizeof link ||
                symlink(target, link) != 0) {
                note_set(note, note_size, "render: %s: cannot link a frame for gait.gif: %s", link,
                         strerror(errno));
                rc = -1;
                break;
            }
            total++;
        }
        v->from[k] = count;
    }
    int first = 0; /* the size of the first clip that has frames */
    while (first + 1 < n_clips && clips[first].frames <= 0)
        first++;
    int w = clips[first].width / 2, h = clips[first].height / 2;
    if (!rc && total > 0) {
        char in[VPATH + 16], tmp[VPATH], out[VPATH], rate[16], nframes[16], filter[160];
        snprintf(in, sizeof in, "%s/%%04d.png", links);
        snprintf(tmp, sizeof tmp, "%s/gait.gif.tmp", dir);
        snprintf(out, sizeof out, "%s/gait.gif", dir);
        snprintf(rate, sizeof rate, "%d", RENDER_GIF_FPS);
        snprintf(nframes, sizeof nframes, "%d", total);
        /* one palette for the whole loop (stats of what moves), so the GIF
           stays small and does not flicker between frames */
        snprintf(filter, sizeof filter,
                 "scale=%d:%d:flags=lanczos,split[a][b];[a]palettegen=stats_mode=diff[p];"
                 "[b][p]paletteuse",
                 w, h);
        char *argv[] = {NULL, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
                        "-framerate", rate, "-start_number", "0", "-i", in, "-frames:v", nframes,
                        "-vf", filter, "-loop", "0", "-fflags", "+bitexact", "-f", "gif", tmp,
                        NULL};
        rc = run_ffmpeg(ffmpeg, argv, tmp, out, note, note_size);
    }
    for (int i = 0; i < total; i++) {
        if (snprintf(link, sizeof link, "%s/%04d.png", links, i) < (int)sizeof link)
            unlink(link);
    }
    rmdir(links);
    if (rc || total == 0)
        return -1;
    snprintf(v->name, sizeof v->name, "gait.gif");
    v->frames = total;
    v->interval_ms = 1000 / RENDER_GIF_FPS;
    v->width = w, v->height = h;
    return 0;
}

int render_videos(const char *dir, const RenderClip *clips, int n_clips, RenderVideo *out,
                  char *note, size_t note_size)
{
    note[0] = '\0';
    if (n_clips > RENDER_MAX_CLIPS)
        n_clips = RENDER_MAX_CLIPS;
    int n_have = 0;
    for (int k = 0; k < n_clips; k++)
        n_have += clips[k].frames > 0;
    if (n_have == 0)
        return 0;
    char ffmpeg[VPATH];
    if (find_on_path("ffmpeg", ffmpeg, sizeof ffmpeg) != 0) {
        char names[RENDER_MAX_CLIPS * 24] = "";
        size_t len = 0;
        for (int k = 0; k < n_clips && len < sizeof names; k++)
            len += (size_t)snprintf(names + len, sizeof names - len, "%s.mp4, ", clips[k].name);
        note_set(note, note_size,
                 "render: ffmpeg is not on PATH: no %sgait.gif (the frames are in "
                 "%s/frames; `make deps` installs it)",
                 names, dir);
        return 0;
    }
    int n = 0;
    for (int k = 0; k < n_clips; k++)
        if (clips[k].frames > 0 && mp4_of_clip(ffmpeg, dir, &clips[k], &out[n], note, note_size) == 0)
            n++;
    if (gif_of_clips(ffmpeg, dir, clips, n_clips, &out[n], note, note_size) == 0)
        n++;
    return n;
}
