/* The fdem command-line tool: one function per subcommand. */
#ifndef FDEM_CLI_H
#define FDEM_CLI_H

#include <stdio.h>

#include "fdem/scene.h"

typedef struct cli_command {
  const char *name;
  const char *summary;
  int (*run)(int argc, char **argv);
  void (*usage)(FILE *out);
} cli_command;

int cmd_validate(int argc, char **argv);
void usage_validate(FILE *out);
int cmd_mesh(int argc, char **argv);
void usage_mesh(FILE *out);
int cmd_run(int argc, char **argv);
void usage_run(FILE *out);
int cmd_inspect(int argc, char **argv);
void usage_inspect(FILE *out);
int cmd_bench(int argc, char **argv);
void usage_bench(FILE *out);
int cmd_verify(int argc, char **argv);
void usage_verify(FILE *out);
int cmd_partition(int argc, char **argv);
void usage_partition(FILE *out);

/* True when argv holds -h or --help. */
int cli_wants_help(int argc, char **argv);

/* Loads a scene file, printing every diagnostic to stderr on failure.
 * Returns the process exit code (0 on success). */
int cli_load_scene(const char *path, fdem_scene *scene);

#endif
