/* A run: one scene from mesh to results folder, the same for the CLI and
 * the daemon's workers.
 *
 * fdem_run() meshes the scene, builds the model and the simulation, and
 * advances it to the end time, writing into `dir`:
 *   scene.json      the document as given (a resumed run reads it back)
 *   history.csv     one row per history interval
 *   events.csv      one row per crack element that breaks
 *   results.h5/.xmf mesh and snapshots (docs/results.md)
 *   checkpoint.bin  the whole state, with every snapshot and when stopped
 *   summary.json    what happened and what it cost
 * With `resume` it continues from DIR/checkpoint.bin and ends bit for bit
 * where a run never stopped would have (tested by tests/resume_test.sh).
 *
 * The host watches through an observer: it sees every history row and every
 * fracture event as it is written, and can stop the run from `progress`.
 * A stopped run writes a checkpoint first, so it can be resumed.
 */
#ifndef FDEM_RUN_H
#define FDEM_RUN_H

#include <signal.h>
#include <stdint.h>

#include "fdem/mesh.h"
#include "fdem/sim.h"

/* Known once the model is built. */
typedef struct fdem_run_start {
  fdem_mesh_stats mesh;
  fdem_status_report initial; /* state at the first step run (after a resume: the checkpoint's) */
  int resumed;
  int64_t history_rows;       /* rows already written before this start (0 unless resumed) */
  int64_t events;             /* fracture events already written before this start */
  /* What a viewer needs to draw the model (valid only during started()): */
  double bounds[6];           /* m: xmin, ymin, zmin, xmax, ymax, zmax of the reference nodes */
  /* The fluid's wetted cavity surface at t = 0: 9 doubles (3 corners, m,
   * reference positions) per triangle, facing into the cavity; 0 and NULL
   * when the scene has no fluid. */
  const double *cavity_positions;
  int64_t cavity_triangles;
} fdem_run_start;

typedef struct fdem_run_observer {
  void *user;
  /* After the model is built and, when resuming, the checkpoint read. */
  void (*started)(const fdem_run_start *s, void *user);
  /* After history row `row` (0-based over the whole run) and the fracture
   * events [first_event, r->n_events) were written. Nonzero stops the run
   * with FDEM_ERR_IO. */
  int (*history)(const fdem_status_report *r, int64_t row, int64_t first_event, void *user);
  /* About every `progress_seconds` of wall time; nonzero stops the run
   * (FDEM_ERR_CANCELLED), after a checkpoint. */
  int (*progress)(const fdem_status_report *r, void *user);
  /* Just before each checkpoint is written (every snapshot, and on a stop).
   * A resumed run goes on after the checkpoint's last history row, so what
   * the observer keeps of the rows and events so far must be durable when
   * this returns (a store that batches rows commits them here). Nonzero
   * stops the run with FDEM_ERR_IO. Optional. */
  int (*checkpoint)(void *user);
  double progress_seconds;
} fdem_run_observer;

typedef struct fdem_run_options {
  const char *dir;  /* output folder; created if missing */
  int resume;       /* continue from dir/checkpoint.bin (scene from dir/scene.json) */
  double lock_wait_seconds; /* how long to wait while another process still holds dir/run.lock (0: fail at once) */
  const volatile sig_atomic_t *stop; /* optional: set (by a signal handler) to give up that wait */
} fdem_run_options;

/* Runs `scene` (NULL when resuming: read from dir/scene.json). On return
 * *summary_json (may be NULL) holds the summary document (free with free()),
 * also written to dir/summary.json; it is produced for failed and cancelled
 * runs too. */
fdem_status fdem_run(const fdem_scene *scene, const fdem_run_options *opt, const fdem_run_observer *obs,
                     char **summary_json, fdem_error *err);

/* The report's quality figures and warnings as one JSON object, text to
 * free with free(): {"quality": {...}, "warnings": ["...", ...]} (the same
 * as summary.json's; docs/results.md). */
char *fdem_report_quality_json(const fdem_status_report *r);

/* Creates a folder and its parents (mode 0755); 0 or -1 with errno. */
int fdem_make_dirs(const char *path);

#endif
