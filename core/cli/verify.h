/* fdem verify: accuracy against cost.
 *
 * A case is a scene generator plus an answer the code did not compute (a
 * closed form, a published solution). It runs at several levels (mesh
 * sizes, or load increments for a single element) and, where time
 * integration matters, at two safety factors; each run is one row: what
 * was measured, what was expected, the error, and what it cost. The report
 * (verify_report.c) turns the rows into docs/accuracy.md: error against
 * wall time, observed order, grid convergence index, and the cost of 5%
 * and 1%.
 */
#ifndef FDEM_CLI_VERIFY_H
#define FDEM_CLI_VERIFY_H

#include <stdint.h>
#include <stdio.h>

#include "fdem/mesh.h"
#include "fdem/sim.h"

#define VERIFY_MAX_LEVELS 6

typedef struct verify_row {
  const char *case_name;
  double level;      /* the varied parameter: mesh size h (m) or, for one element, load increments */
  double safety;     /* run/safety_factor */
  int64_t tets, cracks, steps;
  double dt;         /* s, the run's time step (a sliver shows here) */
  double wall, cpu;  /* s: wall clock and process CPU time of the run */
  double value, expected, error; /* error = value / expected - 1 */
  int failed;        /* the run itself failed (message in note) */
  char note[160];
} verify_row;

typedef struct verify_case {
  const char *name;
  const char *quantity;   /* what is measured, with its unit */
  const char *reference;  /* where the expected value comes from */
  const char *level_name; /* "h (m)" or what else varies */
  int refine_down;        /* 1: smaller level is finer (mesh size); 0: larger is finer (increments) */
  double levels[VERIFY_MAX_LEVELS]; /* coarse to fine; 0 ends the list */
  int quick_levels;       /* how many of the coarsest levels --quick runs (0: not in --quick) */
  double safety[2];       /* second safety factor, 0: none */
  /* --quick passes when |error| at its finest level is below this and the
   * error shrinks level to level (unless converges is 0). */
  double quick_tolerance;
  int converges;          /* 0: the error is a model error that refinement does not remove */
  const char *why_tolerance; /* the measured figure the tolerance comes from */
  int (*run)(const struct verify_case *vc, double level, double safety, verify_row *row);
} verify_case;

extern const verify_case verify_cases[];
extern const int verify_case_count;

/* The runners (verify_cases_solid.c, verify_cases_fracture.c): one run at
 * one level and safety factor, its row filled; 0, or -1 when it failed. */
int verify_lame_sphere(const verify_case *vc, double h, double safety, verify_row *row);
int verify_lame_cylinder(const verify_case *vc, double h, double safety, verify_row *row);
int verify_p_wave(const verify_case *vc, double h, double safety, verify_row *row);
int verify_p_wave_cracks(const verify_case *vc, double h, double safety, verify_row *row);
int verify_tension_bar(const verify_case *vc, double h, double safety, verify_row *row);
int verify_crack_mode_I(const verify_case *vc, double level, double safety, verify_row *row);
int verify_crack_mode_II(const verify_case *vc, double level, double safety, verify_row *row);
int verify_penny(const verify_case *vc, double h, double safety, verify_row *row);
int verify_pressure_slope(const verify_case *vc, double h, double safety, verify_row *row);
int verify_radial_hf(const verify_case *vc, double h, double safety, verify_row *row);
int verify_block_on_slab(const verify_case *vc, double h, double safety, verify_row *row);
int verify_collision(const verify_case *vc, double h, double safety, verify_row *row);
int verify_brazilian(const verify_case *vc, double h, double safety, verify_row *row);
int verify_hubbert_willis(const verify_case *vc, double h, double safety, verify_row *row);


/* A scene, its mesh, model and simulation, from JSON text. */
typedef struct verify_world {
  fdem_scene scene;
  fdem_mesh mesh;
  fdem_model model;
  fdem_sim *sim;
} verify_world;

/* 0 on success; on failure the reason is in row->note and row->failed is set. */
int verify_world_make(verify_world *w, const char *json, verify_row *row);
/* Every following world with breakable.insertion "adaptive" (on) or as its scene says. */
void verify_set_adaptive_insertion(int on);
/* The same, with `edit` applied to the mesh before the model is built
 * (nonzero from it fails). */
int verify_world_make_edited(verify_world *w, const char *json, verify_row *row, int (*edit)(fdem_mesh *mesh));
/* The same, the edit given a context (another body to add, say). */
int verify_world_make_with(verify_world *w, const char *json, verify_row *row, int (*edit)(fdem_mesh *mesh, void *ctx),
                           void *ctx);
void verify_world_free(verify_world *w);
/* Makes slivers: the mesh node nearest the origin moved 99% of the way to
 * the opposite face plane of one of its tets, the first way that inverts
 * no tet (that one and its neighbours flatten). 0, or -1 when no way is
 * found. A mesh edit for verify_world_make_edited(). */
int verify_flatten_one_tet(fdem_mesh *mesh);
/* Fills the cost columns of the row from the world and the clocks started
 * with verify_clock_start(). */
void verify_clock_start(double clocks[2]);
void verify_row_cost(verify_row *row, const verify_world *w, const double clocks[2]);
/* Runs the world to its end time; 0 or -1 with the reason in the row. */
int verify_world_run(verify_world *w, verify_row *row);

/* The report: docs/accuracy.md and its SVG figures in dir; `extra`
 * (markdown, may be NULL) is appended. */
int verify_write_report(const char *dir, const verify_row *rows, int n_rows, const char *command, const char *extra);

/* verify_hard.c: the hard cases (or those named), one CSV row each on
 * stdout and in csv (may be NULL), their markdown section in *markdown
 * (malloc'd; may be NULL). Returns how many did not end as required. */
int verify_run_hard(const char *examples, char **names, int n_names, FILE *csv, char **markdown);
int verify_is_hard_case(const char *name);
void verify_list_hard(FILE *out);

/* Statistics of one case's rows at one safety factor (coarse to fine). */
typedef struct verify_fit {
  int n;                   /* rows used */
  double order;            /* observed order of convergence in the level (NaN: not monotone / too few) */
  double extrapolated;     /* Richardson's limit of the value (NaN when order is) */
  double gci;              /* Roache's grid convergence index of the finest row (fraction; NaN) */
  double cost_5, cost_1;   /* wall s for |error| 5% and 1% (NaN: not reachable on the trend) */
  int cost_5_measured, cost_1_measured; /* 1: a run reached it; 0: extrapolated */
} verify_fit;

void verify_fit_case(const verify_case *vc, const verify_row *rows, int n, verify_fit *fit);

#endif
