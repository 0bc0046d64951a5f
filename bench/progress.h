/* progress.h - where a long clbench run is, on stderr. On a terminal, one status line that is
 * rewritten in place: the scene (i of n), what it is doing, and an estimate of the time left;
 * elsewhere (a log, a pipe) only one line per scene, when it is done. */
#ifndef BRT_PROGRESS_H
#define BRT_PROGRESS_H

typedef struct brt_progress {
    int tty;               /* stderr is a terminal */
    int n, i;              /* scenes, and the one under way (0-based) */
    double t0, scene_t0;   /* when the run and the scene began (ms) */
    double total_w, done_w, cur_w; /* the scenes' weights (their file sizes), in all, done, now */
    int shown;             /* a status line is on the terminal */
    double shown_ms;       /* when it was written (a new one waits PROGRESS_MS after it) */
    char scene[128];
} brt_progress;

/* A run of n scenes whose files are paths[0..n) (their sizes weigh the estimate). */
void brt_progress_init(brt_progress *p, int n, char (*paths)[4096]);
/* Scene i (`name`, read from `path`) begins. */
void brt_progress_scene(brt_progress *p, int i, const char *name, const char *path);
/* On a terminal, the status line: the scene, what printf-style fmt says, and the time left with
 * `frac` (0..1) of this scene done. Nothing elsewhere. */
void brt_progress_note(brt_progress *p, double frac, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* The scene is done: its one line, "clbench: NAME (scene i of n): " what fmt says and the
 * scene's seconds, the status line cleared first. */
void brt_progress_scene_done(brt_progress *p, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
/* Clears the status line (before another message, or at the end). */
void brt_progress_clear(brt_progress *p);

#endif
