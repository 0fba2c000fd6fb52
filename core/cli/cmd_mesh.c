#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fdem/mesh.h"
#include "fdem/sim.h"

void usage_mesh(FILE *out)
{
  fprintf(out, "usage: fdem mesh SCENE.json [--write FILE.msh [--binary]]\n\n"
               "Meshes the scene (Gmsh, or its .msh file), builds the FDEM topology and prints\n"
               "statistics as one JSON object: nodes, tets, crack_elements, surface_faces per\n"
               "named surface, breakable_fraction, size_min/max/mean (mean edge length per tet, m),\n"
               "min/max_dihedral_deg, volume (m^3), mesh_seconds, topology_seconds.\n"
               "--write saves the generated mesh as Gmsh .msh 4.1 (ASCII, or binary with --binary),\n"
               "to inspect in Gmsh or to edit and use as a msh_file geometry.\n");
}

int cmd_mesh(int argc, char **argv)
{
  const char *scene_path = NULL, *write_path = NULL;
  int binary = 0;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--write") && i + 1 < argc) write_path = argv[++i];
    else if (!strcmp(argv[i], "--binary")) binary = 1;
    else if (!scene_path && argv[i][0] != '-') scene_path = argv[i];
    else {
      usage_mesh(stderr);
      return 1;
    }
  }
  if (!scene_path) {
    usage_mesh(stderr);
    return 1;
  }
  fdem_scene s;
  int rc = cli_load_scene(scene_path, &s);
  if (rc) return rc;
  fdem_error err = {0};
  if (write_path && s.geometry.type == FDEM_GEOM_MSH_FILE) {
    fprintf(stderr, "fdem mesh: --write writes a generated mesh; this scene's mesh is a file already (%s)\n",
            s.geometry.msh_path);
    fdem_scene_free(&s);
    return 1;
  }
  if (write_path) {
    fdem_status wst = fdem_mesh_export_msh(&s, write_path, binary, &err);
    if (wst != FDEM_OK) {
      fprintf(stderr, "%s: %s\n", write_path, err.message);
      fdem_scene_free(&s);
      return fdem_status_exit_code(wst);
    }
  }
  fdem_mesh mesh = {0};
  fdem_model model = {0};
  fdem_status st = fdem_mesh_for_scene(&s, &mesh, &err);
  double t0 = fdem_now();
  if (st == FDEM_OK) st = fdem_model_build(&mesh, &s, &model, &err);
  if (st == FDEM_OK) {
    fdem_mesh_stats stats;
    fdem_model_stats(&model, &mesh, &stats);
    stats.topology_seconds = fdem_now() - t0;
    fdem_model_stats_write_json(&model, &stats, stdout);
    fputc('\n', stdout);
  } else {
    fprintf(stderr, "%s: %s: %s\n", scene_path, fdem_status_text(st), err.message);
  }
  fdem_model_free(&model);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
  return fdem_status_exit_code(st);
}
