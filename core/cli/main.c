/* fdem: run the FDEM core from a shell, without the daemon. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdem/comm.h"

#include "cli.h"

static const cli_command commands[] = {
    {"validate", "check a scene file against the schema and its rules", cmd_validate, usage_validate},
    {"mesh", "mesh a scene and print mesh statistics as JSON", cmd_mesh, usage_mesh},
    {"run", "run a scene; write history.csv and summary.json", cmd_run, usage_run},
    {"inspect", "list what a run's output folder holds", cmd_inspect, usage_inspect},
    {"bench", "time the step on a scene's mesh for 1 and 2 threads", cmd_bench, usage_bench},
    {"verify", "run the verification cases: error against cost, docs/accuracy.md", cmd_verify, usage_verify},
    {"partition", "cut a scene's model for N processes: balance, ghosts, bytes per step", cmd_partition, usage_partition},
};
static const int n_commands = sizeof commands / sizeof *commands;

static void usage(FILE *out)
{
  fprintf(out,
          "usage: fdem COMMAND [ARGS]\n"
          "       fdem --version | --help\n\n"
          "3D hydraulic fracturing with the hybrid finite-discrete element method.\n\n"
          "commands:\n");
  for (int i = 0; i < n_commands; i++) fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
  fprintf(out, "\n'fdem COMMAND --help' describes one command.\n"
               "exit codes: 0 ok, 1 usage, 2 invalid input, 3 numerical failure, 4 I/O error, 6 stopped by a signal.\n");
}

int main(int argc, char **argv)
{
  if (argc < 2) {
    usage(stderr);
    return 1;
  }
  if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "version")) {
    printf("fdem %s\n", FDEM_VERSION);
    return 0;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    usage(stdout);
    return 0;
  }
  for (int i = 0; i < n_commands; i++)
    if (!strcmp(argv[1], commands[i].name)) {
      if (cli_wants_help(argc - 2, argv + 2)) {
        commands[i].usage(stdout);
        return 0;
      }
      /* Started by mpirun: one simulation over the ranks (fdem run, fdem bench; docs/scaling.md). */
      int mpi = fdem_comm_launched() && (!strcmp(commands[i].name, "run") || !strcmp(commands[i].name, "bench"));
      fdem_error err = {0};
      if (mpi && fdem_comm_start(&argc, &argv, &err) != FDEM_OK) {
        fprintf(stderr, "fdem: %s\n", err.message);
        return 1;
      }
      int rc = commands[i].run(argc - 2, argv + 2);
      if (mpi) fdem_comm_stop(rc != 0);
      return rc;
    }
  fprintf(stderr, "fdem: unknown command '%s'\n\n", argv[1]);
  usage(stderr);
  return 1;
}
