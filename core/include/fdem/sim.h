/* A simulation: the world that owns one run's state.
 *
 * fdem_sim_create() takes a loaded scene and its FDEM model and builds every
 * array the time step needs (allocation happens here, never in the step).
 * fdem_sim_run() advances to the scene's end time, calling the hooks: the
 * host (CLI, daemon worker) owns threads and I/O, the core owns the physics.
 * Two simulations can live in one process; the core has no globals.
 */
#ifndef FDEM_SIM_H
#define FDEM_SIM_H

#include <stdint.h>

#include "fdem/error.h"
#include "fdem/mesh.h"
#include "fdem/quality.h"
#include "fdem/scene.h"

typedef struct fdem_sim fdem_sim;

/* Which stability limit sets the time step. */
typedef enum { FDEM_DT_ELEMENT, FDEM_DT_CRACK, FDEM_DT_CONTACT, FDEM_DT_FLUID, FDEM_DT_LIMIT_COUNT } fdem_dt_limit;
const char *fdem_dt_limit_name(fdem_dt_limit l);

/* Seconds on a monotonic clock (for timing phases and benchmarks). */
double fdem_now(void);

/* Wall-clock seconds spent per phase of the step (for `fdem bench` and the
 * summary; where time goes is a result too). */
typedef enum { FDEM_PHASE_ELEMENTS, FDEM_PHASE_CRACKS, FDEM_PHASE_CONTACT, FDEM_PHASE_NODES, FDEM_PHASE_LOADS, FDEM_PHASE_ENERGY, FDEM_PHASE_OUTPUT,
               FDEM_PHASE_COUNT } fdem_phase;
const char *fdem_phase_name(fdem_phase p);

typedef struct fdem_energy {
  double kinetic;       /* J, at the current step (mean of the half-step velocities) */
  double strain;        /* J, stored elastic energy of the tets and the crack elements */
  double external_work; /* J, work of loads (gravity, tractions, a prescribed pressure) and prescribed velocities */
  double damping;       /* J, dissipated by viscous and mass-proportional damping */
  double fracture;      /* J, dissipated by crack elements (softening, breaking, friction of their failed faces) */
  double contact;       /* J, taken by contact between free faces: penalty energy stored now + friction dissipated */
  double fluid;         /* J, stored in the injected fluid, less what it stored at t = 0 */
  double injected;      /* J, brought in by the injected fluid (its enthalpy) */
  double pressure_work; /* J, done by the fluid on the rock (integral of P dV; inside the balance, not a load) */
  double flooding;      /* J, lost by the fluid as it fills the open gap of a newly wet crack element at once */
  double initial;       /* J, kinetic + strain at t = 0 */
  double balance_error; /* |kinetic + strain + damping + fracture + contact + fluid + flooding - external_work - injected
                           - initial| / scale */
} fdem_energy;

typedef enum { FDEM_MODE_I, FDEM_MODE_II, FDEM_MODE_MIXED } fdem_fracture_mode;
const char *fdem_fracture_mode_name(fdem_fracture_mode m);

/* One crack element breaking. */
typedef struct fdem_fracture_event {
  double time;          /* s */
  int64_t step;
  int64_t element;      /* crack element index in the model */
  double centroid[3];   /* m, current position */
  double area;          /* m^2, reference area */
  fdem_fracture_mode mode;
  double energy;        /* J dissipated by the element up to its break */
  /* m: the broken face's corners (x, y, z of each, in the element's vertex
   * order) on the crack's mid-surface, the mean of the two sides' copies of
   * each vertex at the step it broke: what a viewer draws. */
  double face[9];
} fdem_fracture_event;

typedef struct fdem_reaction {
  char surface[FDEM_NAME_MAX];
  double force[3]; /* N, force the constraint exerts on the body */
} fdem_reaction;

/* What the hooks see. Pointers stay valid until the next step. */
typedef struct fdem_status_report {
  int64_t step;
  double time, end_time, dt;
  int stopped_by; /* fdem_stop_rule: FDEM_STOP_NONE while it runs (a scalar: reports cross processes) */
  double dt_initial;    /* the step at creation: it falls from there as adaptive insertion adds crack elements */
  int64_t dt_changes;   /* how often it fell */
  double dt_first_change_time; /* s, NaN: never */
  fdem_dt_limit dt_limit;
  int64_t dt_limit_element; /* the tet (or other element) that sets dt */
  double dt_limit_position[3]; /* m, reference centroid of that element (NaN: not an element) */
  fdem_energy energy;
  double balance_error_max; /* the largest energy.balance_error of the history rows so far */
  int n_reactions;
  const fdem_reaction *reactions;
  int64_t broken[3];    /* broken crack elements by mode (I, II, mixed) */
  int64_t cracks_oversized; /* crack elements larger than 3 G_Ic p_f / (4 f_t^2): they break brittly */
  /* Adaptive insertion (all 0 / NaN-free zeros with initial insertion): */
  int adaptive_insertion;
  int64_t crack_elements_live; /* crack elements that exist now (all of them with initial insertion) */
  int64_t released;     /* faces whose node copies are no longer tied */
  int64_t inserted, inserted_late; /* inserted (activated: their copies parted) so far; of those, with a traction
                                      already past the envelope */
  double inserted_energy; /* J the inserted elements stored at insertion (booked as initial energy) */
  int64_t ghost_nodes;  /* over MPI ranks: the node copies this rank receives each step (0: one process) */
  int fluid_active;
  double pressure, volume, mass; /* Pa, m^3, kg of the injected fluid */
  int64_t wet_cracks;   /* broken crack elements connected to the cavity */
  int64_t wet_outside;  /* of those, elements with an edge on the outer boundary: the fluid would escape
                           there, but the model keeps it in (a closed fluid volume) */
  double wet_outside_time; /* s, when the first of them got wet; NaN: none */
  int64_t contacts;     /* node-face pairs in contact */
  int64_t contact_pairs, contact_searches; /* candidate pairs of the last search; searches so far */
  int64_t contact_capped;  /* pair penalties lowered by the stability cap (summed over searches) */
  double contact_capped_fraction; /* the lowest fraction of p_n, p_t a pair got (1: none lowered) */
  double max_pressure, max_pressure_time; /* the maximum of the pressure curve so far */
  double breakdown_pressure, breakdown_time; /* that maximum once a crack element has broken (the seed's
                                                breakdown: the peak of the curve); NaN before */
  double first_crack_pressure, first_crack_time; /* at the first break; NaN before */
  int64_t n_events;     /* fracture events so far; the first n_events of `events` */
  /* Breaks at the edge of the breakable region (an element with a vertex it
   * shares with the unbreakable rock, where a crack cannot run on): how
   * many, and the first one's event index (-1: none). */
  int64_t edge_breaks, first_edge_event;
  double first_edge_time, first_edge_position[3]; /* s, m: that event's (NaN: none) */
  const fdem_fracture_event *events;
  fdem_quality quality; /* fixed once the simulation is built */
  double wall_seconds;
  double phase_seconds[FDEM_PHASE_COUNT];
} fdem_status_report;

typedef struct fdem_hooks {
  void *user;
  /* Every run.history_interval of simulated time (and at t = 0 and the end).
   * Output hooks return nonzero when they could not write: the run then
   * stops with FDEM_ERR_IO rather than go on without its results. */
  int (*history)(const fdem_sim *sim, const fdem_status_report *r, void *user);
  /* Every run.output_interval (and at t = 0 and the end): results snapshots. */
  int (*snapshot)(const fdem_sim *sim, const fdem_status_report *r, void *user);
  /* About every progress_seconds of wall time; return nonzero to cancel. */
  int (*progress)(const fdem_sim *sim, const fdem_status_report *r, void *user);
  double progress_seconds;
} fdem_hooks;

fdem_status fdem_sim_create(const fdem_scene *scene, const fdem_model *model, fdem_sim **out, fdem_error *err);
void fdem_sim_destroy(fdem_sim *sim);

/* Advances n steps (n <= 0: to the end time or max_steps). Hooks may be NULL. */
fdem_status fdem_sim_advance(fdem_sim *sim, int64_t n, const fdem_hooks *hooks, fdem_error *err);

/* Runs to the end time. */
fdem_status fdem_sim_run(fdem_sim *sim, const fdem_hooks *hooks, fdem_error *err);

void fdem_sim_report(const fdem_sim *sim, fdem_status_report *out);
/* Under mpirun (more than one MPI rank): gives this rank its share of the
 * simulation (core/src/rank_plan.c, docs/scaling.md), all ranks alike, after
 * fdem_sim_create and before the first step. Every rank then steps; rank 0
 * alone writes outputs; the history is the one-process run's. Scenes with
 * what the ranks do not divide yet stop with FDEM_ERR_LIMIT, saying what. One
 * rank: nothing to do. */
fdem_status fdem_sim_distribute(fdem_sim *sim, fdem_error *err);
/* After fdem_sim_distribute over several ranks: writes the cut it uses to
 * dir/partition.h5 and dir/partition.xmf (fdem_partition_write: each tet's
 * and node's rank, for ParaView). One rank: writes nothing. */
fdem_status fdem_sim_write_partition(const fdem_sim *sim, const char *dir, fdem_error *err);
int fdem_sim_done(const fdem_sim *sim);
/* Which rule of the scene's run section ends the run now. */
typedef enum fdem_stop_rule {
  FDEM_STOP_NONE, /* it goes on */
  FDEM_STOP_END_TIME,
  FDEM_STOP_MAX_STEPS,
  FDEM_STOP_AFTER_BROKEN,
  FDEM_STOP_AFTER_BREAKDOWN
} fdem_stop_rule;
fdem_stop_rule fdem_sim_stop_rule(const fdem_sim *sim);
/* "end_time", "max_steps", "stop_after_broken", "stop_after_breakdown" (the
 * scene's keys); NULL for FDEM_STOP_NONE. */
const char *fdem_stop_rule_name(int rule);

/* Volume enclosed by a closed set of named surfaces whose faces point out of
 * the rock into the enclosed space (a cavity), at the current positions: m^3. */
double fdem_sim_cavity_volume(const fdem_sim *sim, const char *const *surfaces, int n);

/* Current positions and velocities (SoA, model node order). */
const double *fdem_sim_positions(const fdem_sim *sim, int axis);
const double *fdem_sim_velocities(const fdem_sim *sim, int axis);
const fdem_model *fdem_sim_model(const fdem_sim *sim);
/* Largest damage over the 7 points of crack element c (0 intact, >= 1 failed). */
double fdem_sim_crack_damage(const fdem_sim *sim, int64_t c);
/* 1 when crack element c is broken. */
int fdem_sim_crack_broken(const fdem_sim *sim, int64_t c);
/* For benchmarks: moves every node by a deterministic pseudo-random offset
 * of up to `fraction` times the smallest peak opening of the crack elements
 * (their pre-peak branch: every point opens or closes and slides a little,
 * none is damaged), so that the crack law does the work of a loaded state. */
void fdem_sim_perturb(fdem_sim *sim, double fraction);
/* For benchmarks: one pass of the node phase's force gather alone (loads,
 * element and crack slots, contact), at the current state, storing nothing;
 * returns a checksum. The node phase less this is the cost of the update. */
double fdem_sim_gather_only(const fdem_sim *sim);

#endif
