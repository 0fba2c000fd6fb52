/* The seed case's mesh (slow: meshes ~2e5 tets): statistics in the expected
 * ranges, and the pre-meshing size estimate within a factor 2 of the truth. */
#include "fdem/mesh.h"
#include "test_util.h"

static void check_example(const char *path, double min_tets, double max_tets, double min_cracks)
{
  fdem_scene s;
  fdem_diagnostics d = {0};
  CHECK(fdem_scene_load_file(&s, path, NULL, &d) == FDEM_OK, "%s loads", path);
  fdem_mesh mesh;
  fdem_model m;
  fdem_error err = {0};
  CHECK(fdem_mesh_for_scene(&s, &mesh, &err) == FDEM_OK, "mesh: %s", err.message);
  CHECK(fdem_model_build(&mesh, &s, &m, &err) == FDEM_OK, "topology: %s", err.message);
  fdem_mesh_stats st;
  fdem_model_stats(&m, &mesh, &st);
  printf("%s: %lld tets, %lld crack elements, %lld nodes, size %.4g..%.4g m, min dihedral %.3g deg, %.2f s\n", path,
         (long long)st.tets, (long long)st.crack_elements, (long long)st.nodes, st.size_min, st.size_max,
         st.min_dihedral_deg, st.mesh_seconds);
  CHECK(st.tets >= min_tets && st.tets <= max_tets, "tets %lld outside [%g, %g]", (long long)st.tets, min_tets, max_tets);
  CHECK(st.crack_elements >= min_cracks, "crack elements %lld < %g", (long long)st.crack_elements, min_cracks);
  CHECK(st.min_dihedral_deg > 5, "sliver: min dihedral %.3g deg", st.min_dihedral_deg);
  /* The box minus the cavity, to the faceting error of the cavity. */
  double exact = 0.027 - M_PI * 0.01 * 0.01 * 0.05;
  CHECK_REL(st.volume, exact, 1e-3, "meshed volume");
  double est = fdem_scene_estimate_tets(&s);
  CHECK(est > 0.5 * (double)st.tets && est < 2.0 * (double)st.tets, "estimate %.3g vs %lld tets", est, (long long)st.tets);
  fdem_model_free(&m);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
  fdem_diagnostics_free(&d);
}

int main(int argc, char **argv)
{
  int full = argc > 1 && !strcmp(argv[1], "--full");
  check_example(FDEM_SOURCE_DIR "/api/examples/cavity_injection_coarse.json", 2000, 20000, 1000);
  if (full) check_example(FDEM_SOURCE_DIR "/api/examples/cavity_injection.json", 1.5e5, 2.5e5, 1.5e5);
  return test_finish(full ? "test_seed_mesh --full" : "test_seed_mesh");
}
