/* fdem: run the FDEM core from a shell, without the daemon. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef FDEM_HAVE_MPI
#include <mpi.h>
#endif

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

/* Open MPI's, MPICH's and PMIx's launchers say so in the environment. */
static int launched_by_mpirun(void)
{
  return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK");
}

static int start_mpi(int *argc, char ***argv)
{
#ifdef FDEM_HAVE_MPI
  MPI_Init(argc, argv);
  return 0;
#else
  (void)argc, (void)argv;
  fprintf(stderr, "fdem: started by mpirun, but this fdem is built without MPI (FDEM_MPI); run it alone\n");
  return 1;
#endif
}

/* A rank that failed takes the others with it: they would wait for it at the next step. */
static void stop_mpi(int rc)
{
#ifdef FDEM_HAVE_MPI
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (rc != 0 && size > 1) MPI_Abort(MPI_COMM_WORLD, rc);
  MPI_Finalize();
#else
  (void)rc;
#endif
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
      /* Started by mpirun: one simulation over the ranks (fdem run; docs/scaling.md). */
      int mpi = launched_by_mpirun() && !strcmp(commands[i].name, "run");
      if (mpi && start_mpi(&argc, &argv)) return 1;
      int rc = commands[i].run(argc - 2, argv + 2);
      if (mpi) stop_mpi(rc);
      return rc;
    }
  fprintf(stderr, "fdem: unknown command '%s'\n\n", argv[1]);
  usage(stderr);
  return 1;
}
