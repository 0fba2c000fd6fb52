/* The results file of a run: DIR/results.h5 (HDF5) and DIR/results.xmf
 * (XDMF, so that ParaView 5.11 opens the solid and the cracks with a time
 * slider). Layout: docs/results.md.
 *
 * The file is flushed at every snapshot and the .xmf is rewritten
 * atomically (write, then rename) after it, naming only complete snapshots:
 * a run killed at any point leaves a file whose .xmf never points at
 * missing data.
 */
#ifndef FDEM_RESULTS_H
#define FDEM_RESULTS_H

#include "fdem/error.h"
#include "fdem/sim.h"

typedef struct fdem_results fdem_results;

/* Creates DIR/results.h5 with the mesh, the scene text and the version. */
fdem_status fdem_results_create(const char *dir, const fdem_sim *sim, fdem_results **out, fdem_error *err);
/* Stores the scene document (as given) as the attribute "scene". */
fdem_status fdem_results_scene(fdem_results *res, const char *scene_json, fdem_error *err);
/* Appends one history row and the fracture events not yet written. */
fdem_status fdem_results_history(fdem_results *res, const fdem_status_report *r, fdem_error *err);
/* Appends a snapshot of the current state (positions, displacement,
 * velocity, crack damage, broken faces). */
fdem_status fdem_results_snapshot(fdem_results *res, const fdem_sim *sim, fdem_error *err);
/* What the file holds so far (for checkpoints). */
typedef struct fdem_results_counts {
  int64_t snapshots, history_rows, events;
} fdem_results_counts;
void fdem_results_get_counts(const fdem_results *res, fdem_results_counts *out);

/* Reopens DIR/results.h5 to continue a resumed run: everything written
 * after `keep` (the counts stored with the checkpoint) is dropped. */
fdem_status fdem_results_reopen(const char *dir, const fdem_sim *sim, const fdem_results_counts *keep,
                                fdem_results **out, fdem_error *err);

/* Flushes and closes; NULL is a no-op. */
fdem_status fdem_results_close(fdem_results *res, fdem_error *err);

#endif
