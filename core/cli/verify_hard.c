/* Hard cases: scenes at the edge of what the method takes (stiff penalties,
 * a stiff fluid, near-incompressible rock, slivers, impact, fragmentation,
 * a vapour floor, cracks that reach the outer boundary, fast injection,
 * safety factor 1, heavy damping, crushing). Each must end bounded and
 * physical, or stop with a numerical-failure error that names its cause:
 * never NaN, never a silent blow-up. "Bounded" here: every energy finite,
 * the energy balance within 5% at every history row, no node faster than
 * ten times the case's own speed scale (an impact's speed, or the particle
 * velocity sigma / (rho c_p) of the loads, with a floor of 1 m/s). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "verify.h"

#define HARD_BALANCE_MAX 0.05

/* Reads an example scene (a shipped file) and applies `edit` to it. */
static char *example_with(const char *examples, const char *name, void (*edit)(cJSON *doc))
{
  char path[1200];
  snprintf(path, sizeof path, "%s/%s.json", examples, name);
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  static char buf[1 << 16];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  cJSON *doc = cJSON_Parse(buf);
  if (!doc) return NULL;
  edit(doc);
  char *text = cJSON_PrintUnformatted(doc);
  cJSON_Delete(doc);
  return text;
}

static cJSON *member(cJSON *doc, const char *a, const char *b)
{
  cJSON *o = cJSON_GetObjectItem(doc, a);
  return b ? cJSON_GetObjectItem(o, b) : o;
}

static void set_number(cJSON *o, const char *name, double v)
{
  if (cJSON_GetObjectItem(o, name)) cJSON_ReplaceItemInObject(o, name, cJSON_CreateNumber(v));
  else cJSON_AddNumberToObject(o, name, v);
}

static void seed_short(cJSON *doc, double end_time)
{
  set_number(member(doc, "run", NULL), "end_time", end_time);
}

static void edit_rate_1000(cJSON *doc)
{
  cJSON *inj = member(doc, "fluid", "injection");
  set_number(inj, "rate", 1e-2); /* the seed's 1e-5 m^3/s times 1000 */
  seed_short(doc, 1e-4);
}

static void edit_safety_1(cJSON *doc)
{
  set_number(member(doc, "run", NULL), "safety_factor", 1.0);
  seed_short(doc, 1.2e-3);
}

static void edit_table1_damping(cJSON *doc)
{
  cJSON *mat = member(doc, "material", NULL);
  cJSON_DeleteItemFromObject(mat, "damping_ratio");
  set_number(mat, "damping_coefficient", 4.3e6); /* the seed's mu read literally, Pa s */
  seed_short(doc, 1.6e-3);
}

static void edit_fluid_stiff(cJSON *doc)
{
  set_number(member(doc, "fluid", NULL), "bulk_modulus", 1e11);
  seed_short(doc, 1.2e-3);
}

static void edit_strips_crush(cJSON *doc)
{
  /* the upper strip driven 100 times faster (5 m/s, ramped over 20 us), for 0.2 ms: about 1 mm */
  cJSON *bcs = member(doc, "boundary_conditions", NULL), *bc;
  cJSON_ArrayForEach(bc, bcs)
  {
    cJSON *v = cJSON_GetObjectItem(bc, "value");
    if (!cJSON_IsObject(v)) continue;
    cJSON *vals = cJSON_GetObjectItem(v, "values"), *times = cJSON_GetObjectItem(v, "times");
    cJSON_ReplaceItemInArray(vals, 1, cJSON_CreateNumber(-5.0));
    cJSON_ReplaceItemInArray(times, 1, cJSON_CreateNumber(2e-5));
  }
  set_number(member(doc, "mesh", NULL), "size_far", 0.004);
  seed_short(doc, 2e-4);
}

/* A small breakable bar, pulled at its far end (velocity v) from a fixed
 * end, with the given penalties (multiples of E). */
static char *pulled_bar(double v, double fracture, double contact, double end_time, double nu)
{
  char *text = malloc(4096);
  snprintf(text, 4096,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.06, 0.03, 0.03]}, \"mesh\": {\"size_far\": 0.01},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": %g, \"damping_ratio\": 0.5,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 2e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 1, \"friction_angle_deg\": 23, \"normal_contact_penalty\": %g,"
           "  \"tangential_contact_penalty\": %g, \"fracture_penalty\": %g},"
           " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"
           "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\", \"value\": %g}],"
           " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": %g}}",
           nu, contact * 10e9, contact * 10e9, fracture * 10e9, v, end_time);
  return text;
}

static char *case_penalties_1000E(const char *ex)
{
  (void)ex;
  return pulled_bar(0.5, 1000, 1000, 1e-4, 0.27);
}

/* A breakable bar hit at one end at 50 m/s (a stress of rho c_p v ~ 270 MPa,
 * 500 f_t): it shatters into fragments that then touch one another. */
static char *case_impact_50(const char *ex)
{
  (void)ex;
  return pulled_bar(-50, 10, 20, 4e-5, 0.27);
}

/* Rock of nu = 0.49 (bulk modulus 33 G) around a pressurized cavity: linear
 * tets lock; the step is set by the P-wave. */
static char *case_nu_049(const char *ex)
{
  (void)ex;
  char *text = malloc(4096);
  snprintf(text, 4096,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.1],"
           "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.01}},"
           " \"mesh\": {\"size_near\": 0.005, \"size_far\": 0.025},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.49, \"damping_ratio\": 0.5},"
           " \"boundary_conditions\": [{\"type\": \"pressure\", \"surface\": \"cavity\","
           "   \"value\": {\"times\": [0, 2e-4], \"values\": [0, 1e6]}}],"
           " \"damping\": {\"mass_proportional_ratio\": 1.0, \"mass_proportional_frequency\": 3000},"
           " \"run\": {\"end_time\": 4e-4}}");
  return text;
}

/* A sphere cavity with a trickle of fluid inside a box pulled apart on all
 * sides: the cavity grows faster than its mass, P falls to the floor. */
static char *case_pressure_floor(const char *ex)
{
  (void)ex;
  char *text = malloc(4096);
  char pull[1024] = "";
  const char *faces[] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int i = 0; i < 6; i++) {
    char one[160];
    snprintf(one, sizeof one, "%s{\"type\": \"velocity\", \"surface\": \"box_%s\", \"component\": \"%c\", \"value\": %g}",
             i ? ", " : "", faces[i], "xyz"[i / 2], i % 2 ? 0.2 : -0.2);
    strcat(pull, one);
  }
  snprintf(text, 4096,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.1, 0.1, 0.1],"
           "  \"cavity\": {\"shape\": \"sphere\", \"radius\": 0.01}},"
           " \"mesh\": {\"size_near\": 0.004, \"size_far\": 0.02},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 0.5},"
           " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"initial_pressure\": 1e5,"
           "   \"pressure_floor\": 2.3e3, \"wetted_surfaces\": [\"cavity\"], \"injection\": {\"type\": \"rate\", \"rate\": 1e-9}},"
           " \"boundary_conditions\": [%s], \"run\": {\"end_time\": 2e-4}}",
           pull);
  return text;
}

/* Fluid driven into a cavity 20 mm from a face of a small breakable box:
 * the cracks run to the outer boundary. */
static char *case_crack_to_boundary(const char *ex)
{
  (void)ex;
  char *text = malloc(4096);
  snprintf(text, 4096,
           "{\"geometry\": {\"type\": \"box_with_cavity\", \"size\": [0.06, 0.06, 0.06],"
           "  \"cavity\": {\"shape\": \"cylinder\", \"radius\": 0.008, \"length\": 0.02, \"axis\": [0, 0, 1]}},"
           " \"mesh\": {\"size_near\": 0.005, \"size_far\": 0.01},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 1.0,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 10e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 10, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 200e9,"
           "  \"tangential_contact_penalty\": 200e9, \"fracture_penalty\": 100e9},"
           " \"fluid\": {\"bulk_modulus\": 2.2e9, \"reference_density\": 1000, \"injection\": {\"type\": \"rate\", \"rate\": 2e-5}},"
           " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"cavity_ends\"}],"
           " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1.2e-3}}");
  return text;
}

/* A compressed breakable block whose mesh gets slivers: one interior node
 * moved 99% of the way to the plane of the opposite face of one of its
 * tets (that tet and its neighbours flatten, none inverts). */
static char *case_slivers(const char *ex)
{
  (void)ex;
  char *text = malloc(4096);
  snprintf(text, 4096,
           "{\"geometry\": {\"type\": \"box\", \"size\": [0.05, 0.05, 0.05]}, \"mesh\": {\"size_far\": 0.01},"
           " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 0.5,"
           "  \"tensile_strength\": 0.5e6, \"cohesion\": 2e6, \"mode_I_fracture_energy\": 0.1,"
           "  \"mode_II_fracture_energy\": 1, \"friction_angle_deg\": 23, \"normal_contact_penalty\": 100e9,"
           "  \"tangential_contact_penalty\": 100e9, \"fracture_penalty\": 100e9},"
           " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_zmin\"},"
           "   {\"type\": \"velocity\", \"surface\": \"box_zmax\", \"component\": \"z\", \"value\": -0.5}],"
           " \"breakable\": {\"type\": \"all\"}, \"run\": {\"end_time\": 1e-4, \"max_steps\": 200000}}");
  return text;
}

#define SEED_CASE(fn, edit) \
  static char *fn(const char *ex) { return example_with(ex, "cavity_injection_coarse", edit); }
SEED_CASE(case_rate_1000, edit_rate_1000)
SEED_CASE(case_safety_1, edit_safety_1)
SEED_CASE(case_table1_damping, edit_table1_damping)
SEED_CASE(case_fluid_stiff, edit_fluid_stiff)
static char *case_strips_crush(const char *ex) { return example_with(ex, "brazilian_disc", edit_strips_crush); }

typedef struct hard_case {
  const char *name;
  const char *what;
  char *(*scene)(const char *examples); /* malloc'd or cJSON text; free() */
  double speed_scale;                   /* m/s */
  int reaches_outside;                  /* 1: the wet cracks must reach the outer boundary (and say so) */
  int (*edit_mesh)(fdem_mesh *mesh);    /* NULL, or what is done to the mesh before the model is built */
} hard_case;

static const hard_case hard_cases[] = {
    {"penalties_1000E", "fracture and contact penalties of 1000 E, a bar pulled apart", case_penalties_1000E, 1, 0, NULL},
    {"fluid_K_1e11", "a fluid of K = 1e11 Pa filling the seed's thin wet cracks (coarse seed)", case_fluid_stiff, 1, 0, NULL},
    {"nu_0.49", "nu = 0.49 around a pressurized cavity", case_nu_049, 1, 0, NULL},
    {"sliver_mesh", "a compressed breakable block whose mesh has slivers (one node moved 99% onto a face plane)",
     case_slivers, 1, 0, verify_flatten_one_tet},
    {"impact_50ms", "a breakable bar hit at 50 m/s: fragmentation, many new contacts", case_impact_50, 50, 0, NULL},
    {"pressure_floor", "a cavity pulled open faster than its mass grows: P at the floor", case_pressure_floor, 1, 0, NULL},
    {"crack_to_boundary", "injection cracks reaching the outer faces of a small box", case_crack_to_boundary, 1, 1, NULL},
    {"rate_1000x", "the coarse seed case injected 1000 times faster (1e-2 m^3/s)", case_rate_1000, 20, 0, NULL},
    {"safety_1", "the coarse seed case at safety factor 1", case_safety_1, 1, 0, NULL},
    {"table1_damping", "the coarse seed case with the seed's mu = 4.3e6 Pa s read literally", case_table1_damping, 1, 0, NULL},
    {"strips_crushing", "a Brazilian disc, the upper strip driven at 5 m/s for 0.2 ms (about 1 mm)", case_strips_crush, 5, 0, NULL},
};
static const int hard_case_count = sizeof hard_cases / sizeof *hard_cases;

static double max_speed(const verify_world *w)
{
  const double *vx = fdem_sim_velocities(w->sim, 0), *vy = fdem_sim_velocities(w->sim, 1),
               *vz = fdem_sim_velocities(w->sim, 2);
  double best = 0;
  for (int64_t i = 0; i < w->model.n_nodes; i++) {
    double v = vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i];
    if (!(v <= best)) best = v; /* NaN wins: it must be seen */
  }
  return sqrt(best);
}

/* One hard case; 0 when it ended as required. */
static int run_hard(const hard_case *hc, const char *examples, char *line, size_t size)
{
  verify_row row = {.case_name = hc->name};
  char *text = hc->scene(examples);
  if (!text) {
    snprintf(line, size, "%s,not run,,,,,,\"cannot read %s\"\n", hc->name, examples);
    return 1;
  }
  double clocks[2];
  verify_clock_start(clocks);
  verify_world w;
  int made = verify_world_make_edited(&w, text, &row, hc->edit_mesh) == 0;
  free(text);
  if (!made) {
    snprintf(line, size, "%s,not built,,,,,,\"%s\"\n", hc->name, row.note);
    return 1;
  }
  fdem_error err = {0};
  fdem_status st = FDEM_OK;
  double vmax = 0;
  int finite = 1;
  while (st == FDEM_OK && !fdem_sim_done(w.sim)) {
    st = fdem_sim_advance(w.sim, 50, NULL, &err);
    double v = max_speed(&w);
    if (!(v <= vmax)) vmax = v; /* not fmax: a NaN must stay seen */
    fdem_status_report r;
    fdem_sim_report(w.sim, &r);
    finite &= isfinite(vmax) && isfinite(r.energy.kinetic) && isfinite(r.energy.strain) && isfinite(r.pressure);
  }
  fdem_status_report r;
  fdem_sim_report(w.sim, &r);
  verify_row_cost(&row, &w, clocks);
  double limit = 10 * fmax(hc->speed_scale, 1.0);
  fdem_mesh_stats ms;
  fdem_model_stats(&w.model, &w.mesh, &ms);
  int ok;
  const char *outcome;
  char why[600];
  if (st == FDEM_OK) {
    outcome = "ran";
    ok = finite && r.balance_error_max < HARD_BALANCE_MAX && vmax < limit;
    char outside[96] = "";
    if (r.wet_outside > 0)
      snprintf(outside, sizeof outside, "; wet cracks at the outer boundary from t = %.3g s (warned)", r.wet_outside_time);
    else if (hc->reaches_outside)
      ok = 0, snprintf(outside, sizeof outside, "; NO wet crack reached the outer boundary");
    char fluid[96] = "";
    if (r.fluid_active && isfinite(r.breakdown_pressure))
      snprintf(fluid, sizeof fluid, ", P %.4g Pa, P_b %.4g Pa", r.pressure, r.breakdown_pressure);
    else if (r.fluid_active)
      snprintf(fluid, sizeof fluid, ", P %.4g Pa (no breakdown)", r.pressure);
    snprintf(why, sizeof why,
             "%s; %lld broken%s, balance <= %.2g, v_max %.3g m/s (limit %.3g), dt %.3g s (%s), "
             "min dihedral %.3g deg%s",
             ok ? "bounded" : "NOT BOUNDED", (long long)r.n_events, fluid, r.balance_error_max, vmax,
             limit, r.dt, fdem_dt_limit_name(r.dt_limit), ms.min_dihedral_deg, outside);
  } else {
    outcome = "stopped";
    ok = st == FDEM_ERR_NUMERICAL && finite;
    snprintf(why, sizeof why, "%s: %.300s", ok ? "clear stop" : "UNCLEAR STOP", err.message);
  }
  for (char *p = why; *p; p++)
    if (*p == '"') *p = '\'';
  snprintf(line, size, "%s,%s,%lld,%lld,%lld,%.4g,%.3g,\"%s\"\n", hc->name, outcome, (long long)row.tets,
          (long long)row.cracks, (long long)row.steps, row.wall, r.time, why);
  verify_world_free(&w);
  return ok ? 0 : 1;
}

int verify_run_hard(const char *examples, char **names, int n_names, FILE *csv, char **markdown)
{
  int failed = 0;
  size_t md_size = 0;
  FILE *md = markdown ? open_memstream(markdown, &md_size) : NULL;
  const char *header = "case,outcome,tets,crack_elements,steps,wall_s,time_s,verdict\n";
  printf("%s", header);
  if (csv) fprintf(csv, "%s", header);
  if (md)
    fprintf(md, "\n## Hard cases\n\nEach must end bounded (energies finite, the balance within %g%% at every "
                "history row, no node faster than 10 times the case's speed scale) or stop with a numerical-failure "
                "error naming its cause.\n\n| case | scene | outcome | tets | crack el. | steps | wall (s) | "
                "reached t (s) | verdict |\n|---|---|---|---|---|---|---|---|---|\n",
            100 * HARD_BALANCE_MAX);
  for (int i = 0; i < hard_case_count; i++) {
    int want = n_names == 0;
    for (int k = 0; k < n_names; k++) want |= !strcmp(names[k], hard_cases[i].name);
    if (!want) continue;
    char line[1400];
    int bad = run_hard(&hard_cases[i], examples, line, sizeof line);
    failed += bad;
    printf("%s", line);
    fflush(stdout);
    if (csv) fprintf(csv, "%s", line);
    if (md) {
      /* CSV to a table row: fields split on the first seven commas */
      char *f[8] = {line};
      for (int k = 1; k < 8; k++) {
        char *c = strchr(f[k - 1], ',');
        f[k] = c ? (*c = 0, c + 1) : (char *)"";
      }
      f[7][strcspn(f[7], "\n")] = 0;
      size_t len = strlen(f[7]); /* the verdict without its CSV quotes */
      if (len >= 2 && f[7][0] == '"' && f[7][len - 1] == '"') f[7][len - 1] = 0, f[7]++;
      fprintf(md, "| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", f[0], hard_cases[i].what, f[1], f[2], f[3], f[4],
              f[5], f[6], f[7]);
    }
  }
  if (md) fclose(md);
  return failed;
}

int verify_is_hard_case(const char *name)
{
  for (int i = 0; i < hard_case_count; i++)
    if (!strcmp(hard_cases[i].name, name)) return 1;
  return 0;
}

void verify_list_hard(FILE *out)
{
  for (int i = 0; i < hard_case_count; i++) fprintf(out, "%-16s (hard) %s\n", hard_cases[i].name, hard_cases[i].what);
}
