/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_video.h - the gaits as videos: ffmpeg (a Debian dependency,
 * `make deps`) encodes the numbered frames render_life wrote into
 *
 *   DIR/larva.mp4, DIR/adult.mp4   every frame of the stage's run, one
 *       frame every interval_ms = round(1000 frame_dt) ms (frame_dt: the
 *       simulated seconds between two frames), so the video plays in real
 *       time to within half a millisecond per frame; H.264, yuv420p, the
 *       frame padded to even width and height (H.264 needs them);
 *   DIR/gait.gif   a small looping GIF, the larva then the adult (every
 *       stage in order): of each
 *       stage the last RENDER_GIF_FRAMES frames taken every step-th frame
 *       (counted back from the last one), step = max(1, round(1000 /
 *       (RENDER_GIF_FPS interval_ms))), shown at RENDER_GIF_FPS: about
 *       real time, 3 s per stage; half the frame size (width / 2 x
 *       height / 2, rounded down); looping forever.
 *
 * Frame count, size and duration are exact (frames x interval_ms / 1000 s;
 * tests/it_render.sh checks them with ffprobe); the bytes need not be
 * identical between ffmpeg versions.
 *
 * A video is never an error of the render: when ffmpeg is not on PATH, or
 * it fails, the frames stay, and one line saying so is put in note.
 * ffmpeg runs without a shell (any folder name works); its output goes to
 * NAME.tmp first and is renamed into place, so a failed encode leaves no
 * partial video (a previous one of the same name is kept). */
#ifndef MM_RENDER_VIDEO_H
#define MM_RENDER_VIDEO_H

#include <stddef.h>

#define RENDER_GIF_FPS 10
#define RENDER_GIF_FRAMES 30 /* per stage: 3 s at RENDER_GIF_FPS */
#define RENDER_MAX_CLIPS 8 /* one per scored stage */
#define RENDER_MAX_VIDEOS (RENDER_MAX_CLIPS + 1)

/* One stage's numbered frames: DIR/frames/NAME_0000.png .. */
typedef struct RenderClip {
    const char *name;  /* "larva", "adult", "stage1", ... */
    int frames;        /* frames written; 0: the stage has none (no video) */
    double frame_dt;   /* s of simulated time between two frames (> 0) */
    int width, height; /* px of every frame */
} RenderClip;

/* What one video holds (render.txt lists these). */
typedef struct RenderVideo {
    char name[24];      /* "larva.mp4", "adult.mp4", "stage1.mp4", "gait.gif" */
    int frames;         /* frames in the file */
    int interval_ms;    /* ms of video per frame */
    int width, height;  /* px */
    int from[RENDER_MAX_CLIPS]; /* gait.gif: frames taken from each clip */
} RenderVideo;

/* Frame interval of a clip's mp4: round(1000 frame_dt) ms, at least 1.
 * Cannot fail. */
int render_video_interval_ms(double frame_dt);

/* Which frames of a clip go into gait.gif: every *step-th frame (counted
 * back from the last one), *count of them. Cannot fail; 0 frames: 0. */
void render_video_gif_pick(const RenderClip *c, int *step, int *count);

/* Encodes the videos of n_clips (1..RENDER_MAX_CLIPS) clips of folder dir (which holds
 * frames/). Fills out[0..k-1] with the videos written and returns k
 * (0..RENDER_MAX_VIDEOS). note gets "" or one line (no newline) saying
 * why a video is missing: ffmpeg not on PATH, or which file ffmpeg failed
 * on and its last message. */
int render_videos(const char *dir, const RenderClip *clips, int n_clips, RenderVideo *out,
                  char *note, size_t note_size);

#endif
