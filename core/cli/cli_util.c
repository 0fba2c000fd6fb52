#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

int cli_wants_help(int argc, char **argv)
{
  for (int i = 0; i < argc; i++)
    if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) return 1;
  return 0;
}

int cli_load_scene(const char *path, fdem_scene *scene)
{
  fdem_diagnostics diag = {0};
  fdem_limits lim = fdem_limits_default();
  fdem_status st = fdem_scene_load_file(scene, path, &lim, &diag);
  /* The mesh file must be there (fdemd, which reads no file of a client's,
   * must not say which exist: so here, not in the scene's load). */
  if (st == FDEM_OK && scene->geometry.type == FDEM_GEOM_MSH_FILE && access(scene->geometry.msh_path, R_OK) != 0) {
    fdem_diagnostics_add(&diag, "/geometry/path", "cannot read %s: %s", scene->geometry.msh_path, strerror(errno));
    fdem_scene_free(scene);
    st = FDEM_ERR_IO;
  }
  if (st != FDEM_OK) {
    fprintf(stderr, "%s: %s\n", path, fdem_status_text(st));
    fdem_diagnostics_print(&diag, stderr);
  }
  fdem_diagnostics_free(&diag);
  return fdem_status_exit_code(st);
}
