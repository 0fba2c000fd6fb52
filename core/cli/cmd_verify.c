/* fdem verify: run the verification cases (verify_cases.c), print a row per
 * run, check --quick's tolerances, write the rows and the report. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fdem/run.h"
#include "verify.h"

#define MAX_ROWS 256

void usage_verify(FILE *out)
{
  fprintf(out, "usage: fdem verify [--quick | --hard] [--case NAME]... [--out DIR] [--report DIR] [--list]\n"
               "                   [--examples DIR] [--insertion adaptive]\n\n"
               "Runs each verification case (a scene generator and an answer the code does not\n"
               "compute) at every level of refinement and, where time integration matters, at two\n"
               "safety factors, printing one CSV row per run:\n"
               "  case,level,safety,tets,crack_elements,steps,dt_s,wall_s,cpu_s,value,expected,error,note\n"
               "then per case the observed order, Richardson's extrapolation, the grid convergence\n"
               "index and the wall time for 5%% and 1%% error.\n"
               "  --quick       the coarse levels and the first safety factor only, each case checked\n"
               "                against its stated tolerance (exit 1 when one fails); ctest runs this\n"
               "  --hard        only the hard cases: each must end bounded or stop with an error that\n"
               "                names its cause (exit 1 when one does not); a full run does both\n"
               "  --case NAME   only this case (repeatable); --list names them\n"
               "  --examples DIR  the shipped scenes the hard cases start from (api/examples)\n"
               "  --out DIR     also write DIR/verify.csv\n"
               "  --report DIR  write DIR/accuracy.md and DIR/figures/accuracy_error_cost.svg\n"
               "  --insertion adaptive  every case's breakable region with adaptive crack insertion\n"
               "                (breakable.insertion; the cases' own scenes use initial insertion)\n"
               "exit codes: 0 ok, 1 a tolerance failed or usage, 3 a run failed.\n");
}

static int selected(const char *name, char **names, int n)
{
  if (n == 0) return 1;
  for (int i = 0; i < n; i++)
    if (!strcmp(names[i], name)) return 1;
  return 0;
}

static void print_row(FILE *f, const verify_row *r)
{
  fprintf(f, "%s,%.6g,%.3g,%lld,%lld,%lld,%.4g,%.4g,%.4g,%.10g,%.10g,%.6g,\"%s\"\n", r->case_name, r->level,
          r->safety, (long long)r->tets, (long long)r->cracks, (long long)r->steps, r->dt, r->wall, r->cpu, r->value, r->expected,
          r->failed ? NAN : r->error, r->note);
  fflush(f);
}

/* The quick check of one case: its finest quick run within the tolerance
 * and, for a converging case, the error shrinking run to run. */
static int quick_check(const verify_case *vc, const verify_row *rows, int n)
{
  int ok = n > 0;
  for (int i = 0; i < n; i++) ok &= !rows[i].failed;
  if (!ok) {
    printf("# FAIL %s: a run failed\n", vc->name);
    return 0;
  }
  double e = fabs(rows[n - 1].error);
  if (!(e < vc->quick_tolerance)) {
    printf("# FAIL %s: |error| %.3g%% at level %g exceeds %.3g%%\n", vc->name, 100 * e, rows[n - 1].level,
           100 * vc->quick_tolerance);
    ok = 0;
  }
  for (int i = 1; vc->converges && i < n; i++)
    if (!(fabs(rows[i].error) < fabs(rows[i - 1].error))) {
      printf("# FAIL %s: the error does not shrink from level %g (%.3g%%) to %g (%.3g%%)\n", vc->name,
             rows[i - 1].level, 100 * rows[i - 1].error, rows[i].level, 100 * rows[i].error);
      ok = 0;
    }
  if (ok) printf("# ok %s: |error| %.3g%% < %.3g%%%s\n", vc->name, 100 * e, 100 * vc->quick_tolerance,
                 vc->converges ? ", shrinking with refinement" : "");
  return ok;
}

static void print_fit(const verify_case *vc, const verify_row *rows, int n)
{
  verify_fit fit;
  verify_fit_case(vc, rows, n, &fit);
  if (!vc->converges) {
    printf("# %s safety %.2g: a model error that refinement does not remove (no order, no extrapolation)\n",
           vc->name, rows[0].safety);
    return;
  }
  printf("# %s safety %.2g: order %.3g, extrapolated error %+.3g%%, GCI %.3g%%, wall for 5%% %.3g s%s, 1%% %.3g s%s\n",
         vc->name, rows[0].safety, fit.order,
         isfinite(fit.extrapolated) ? 100 * (fit.extrapolated / rows[n - 1].expected - 1) : NAN, 100 * fit.gci,
         fit.cost_5, fit.cost_5_measured ? "" : " (extrapolated)", fit.cost_1, fit.cost_1_measured ? "" : " (extrapolated)");
}

int cmd_verify(int argc, char **argv)
{
  int quick = 0, hard = 0, list = 0, n_names = 0;
  const char *out = NULL, *report = NULL, *examples = "api/examples";
  char **names = calloc((size_t)argc + 1, sizeof *names);
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--quick")) quick = 1;
    else if (!strcmp(argv[i], "--list")) list = 1;
    else if (!strcmp(argv[i], "--hard")) hard = 1;
    else if (!strcmp(argv[i], "--examples") && i + 1 < argc) examples = argv[++i];
    else if (!strcmp(argv[i], "--case") && i + 1 < argc) names[n_names++] = argv[++i];
    else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!strcmp(argv[i], "--report") && i + 1 < argc) report = argv[++i];
    else if (!strcmp(argv[i], "--insertion") && i + 1 < argc && !strcmp(argv[i + 1], "adaptive")) verify_set_adaptive_insertion(1), i++;
    else {
      usage_verify(stderr);
      free(names);
      return 1;
    }
  }
  for (int i = 0; i < n_names; i++) {
    int known = 0;
    for (int c = 0; c < verify_case_count; c++) known |= !strcmp(verify_cases[c].name, names[i]);
    known |= verify_is_hard_case(names[i]);
    if (!known) {
      fprintf(stderr, "fdem verify: unknown case '%s' (fdem verify --list names them)\n", names[i]);
      free(names);
      return 1;
    }
  }
  if (list) {
    for (int c = 0; c < verify_case_count; c++)
      printf("%-16s %s; expected: %s\n", verify_cases[c].name, verify_cases[c].quantity, verify_cases[c].reference);
    verify_list_hard(stdout);
    free(names);
    return 0;
  }
  static verify_row rows[MAX_ROWS];
  int n_rows = 0, failed_runs = 0, failed_checks = 0;
  if (!hard) printf("case,level,safety,tets,crack_elements,steps,dt_s,wall_s,cpu_s,value,expected,error,note\n");
  for (int c = 0; c < verify_case_count && !hard; c++) {
    const verify_case *vc = &verify_cases[c];
    if (!selected(vc->name, names, n_names)) continue;
    int levels = 0;
    while (levels < VERIFY_MAX_LEVELS && vc->levels[levels] > 0) levels++;
    if (quick) levels = vc->quick_levels;
    if (levels == 0) {
      printf("# %s: not in --quick (its coarsest mesh takes minutes)\n", vc->name);
      continue;
    }
    for (int s = 0; s < (quick ? 1 : 2); s++) {
      if (vc->safety[s] <= 0) continue;
      int first = n_rows;
      for (int l = 0; l < levels && n_rows < MAX_ROWS; l++) {
        verify_row *r = &rows[n_rows++];
        memset(r, 0, sizeof *r);
        r->case_name = vc->name;
        r->level = vc->levels[l];
        r->safety = vc->safety[s];
        vc->run(vc, r->level, r->safety, r);
        r->error = r->value / r->expected - 1;
        if (!isfinite(r->error)) r->failed = 1;
        failed_runs += r->failed;
        print_row(stdout, r);
      }
      print_fit(vc, rows + first, n_rows - first);
      if (quick && !quick_check(vc, rows + first, n_rows - first)) failed_checks++;
    }
  }
  /* The hard cases: with --hard, in a full run, or when named. */
  char *hard_md = NULL;
  int hard_failed = 0, named_hard = 0;
  for (int i = 0; i < n_names; i++) named_hard |= verify_is_hard_case(names[i]);
  if ((hard || !quick) && (n_names == 0 || named_hard)) {
    char **only = names;
    int n_only = 0;
    for (int i = 0; i < n_names; i++)
      if (verify_is_hard_case(names[i])) only[n_only++] = names[i];
    FILE *csv = NULL;
    if (out) {
      char path[1200];
      snprintf(path, sizeof path, "%s/hard.csv", out);
      csv = fdem_make_dirs(out) == 0 ? fopen(path, "w") : NULL;
    }
    hard_failed = verify_run_hard(examples, only, n_only, csv, report ? &hard_md : NULL);
    if (csv) fclose(csv);
  }
  if (out && n_rows) {
    char path[1200];
    snprintf(path, sizeof path, "%s/verify.csv", out);
    FILE *f = fdem_make_dirs(out) == 0 ? fopen(path, "w") : NULL;
    if (!f) {
      fprintf(stderr, "fdem verify: cannot write %s\n", path);
      free(names);
      return 4;
    }
    fprintf(f, "case,level,safety,tets,crack_elements,steps,dt_s,wall_s,cpu_s,value,expected,error,note\n");
    for (int i = 0; i < n_rows; i++) print_row(f, &rows[i]);
    fclose(f);
  }
  if (report) {
    char command[512] = "fdem verify";
    for (int i = 0; i < argc; i++)
      if (strlen(command) + strlen(argv[i]) + 2 < sizeof command) strcat(strcat(command, " "), argv[i]);
    if (verify_write_report(report, rows, n_rows, command, hard_md)) {
      fprintf(stderr, "fdem verify: cannot write the report in %s\n", report);
      free(names);
      return 4;
    }
  }
  free(hard_md);
  free(names);
  if (failed_runs) return 3;
  return failed_checks || hard_failed ? 1 : 0;
}
