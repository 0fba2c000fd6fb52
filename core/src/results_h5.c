/* results.h5 + results.xmf writer (layout in docs/results.md).
 *
 * HDF5 1.10 (Debian 12) serializes its API internally but is not used from
 * more than one thread here: a run's results are written by the thread that
 * runs it, between steps. Datasets that grow (history, events) are chunked
 * and extendible; snapshot arrays are chunked and deflated.
 */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fdem/results.h"

#define HISTORY_COLUMNS 19
static const char *const history_columns[HISTORY_COLUMNS] = {
    "step", "time", "dt", "kinetic", "strain", "external_work", "damping", "fracture",
    "balance_error", "broken_I", "broken_II", "broken_mixed", "pressure", "volume", "mass", "wet_cracks",
    "contact", "contacts", "crack_elements"};
#define EVENT_COLUMNS 9
static const char *const event_columns[EVENT_COLUMNS] = {"time", "step", "element", "x", "y", "z",
                                                          "area", "mode", "energy"};

typedef struct snapshot_info {
  double time;
  int64_t step, n_broken;
} snapshot_info;

struct fdem_results {
  char dir[1024], h5_path[1200];
  hid_t file;
  int64_t n_nodes, n_tets, n_cracks, history_rows, events_written;
  int n_snapshots, cap_snapshots;
  snapshot_info *snaps;
  double *buf;      /* n_nodes x 3 scratch */
  int64_t *ibuf;    /* broken faces scratch */
  uint8_t *bbuf;
};

static fdem_status h5_fail(fdem_error *err, const char *what, const char *path)
{
  return fdem_fail(err, FDEM_ERR_IO, "%s: HDF5 failed while %s (disk full or unwritable?)", path, what);
}

/* A chunked, deflated dataset of rows x cols, written whole. */
static int write_2d(hid_t loc, const char *name, hid_t type, int64_t rows, int cols, const void *data)
{
  hsize_t dims[2] = {(hsize_t)rows, (hsize_t)cols};
  hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, NULL);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (rows > 0) {
    hsize_t chunk[2] = {(hsize_t)(rows < 16384 ? rows : 16384), (hsize_t)cols};
    H5Pset_chunk(dcpl, cols > 1 ? 2 : 1, chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 1);
  }
  hid_t ds = H5Dcreate2(loc, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  herr_t st = ds < 0 ? -1 : rows > 0 ? H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : 0;
  if (ds >= 0) H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  return ds < 0 || st < 0 ? -1 : 0;
}

/* An extendible table rows x cols of doubles, created empty. */
static int create_table(hid_t loc, const char *name, int cols, const char *const *names)
{
  hsize_t dims[2] = {0, (hsize_t)cols}, maxd[2] = {H5S_UNLIMITED, (hsize_t)cols}, chunk[2] = {256, (hsize_t)cols};
  hid_t space = H5Screate_simple(2, dims, maxd);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, chunk);
  hid_t ds = H5Dcreate2(loc, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  int bad = ds < 0;
  if (!bad) {
    /* Column names as one comma-separated string attribute. */
    char list[512] = "";
    for (int i = 0; i < cols; i++) {
      if (i) strncat(list, ",", sizeof list - strlen(list) - 1);
      strncat(list, names[i], sizeof list - strlen(list) - 1);
    }
    hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, strlen(list) + 1);
    hid_t as = H5Screate(H5S_SCALAR);
    hid_t at = H5Acreate2(ds, "columns", str, as, H5P_DEFAULT, H5P_DEFAULT);
    bad |= at < 0 || H5Awrite(at, str, list) < 0;
    if (at >= 0) H5Aclose(at);
    H5Sclose(as);
    H5Tclose(str);
    H5Dclose(ds);
  }
  H5Pclose(dcpl);
  H5Sclose(space);
  return bad ? -1 : 0;
}

static int append_rows(hid_t loc, const char *name, int64_t *rows, int cols, int64_t n, const double *data)
{
  if (n == 0) return 0;
  hid_t ds = H5Dopen2(loc, name, H5P_DEFAULT);
  if (ds < 0) return -1;
  hsize_t newd[2] = {(hsize_t)(*rows + n), (hsize_t)cols}, start[2] = {(hsize_t)*rows, 0}, count[2] = {(hsize_t)n, (hsize_t)cols};
  int bad = H5Dset_extent(ds, newd) < 0;
  hid_t fs = H5Dget_space(ds);
  bad |= H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0;
  hid_t ms = H5Screate_simple(2, count, NULL);
  bad |= H5Dwrite(ds, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, data) < 0;
  H5Sclose(ms);
  H5Sclose(fs);
  H5Dclose(ds);
  if (!bad) *rows += n;
  return bad ? -1 : 0;
}

static int string_attribute(hid_t loc, const char *name, const char *text)
{
  hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, strlen(text) + 1);
  hid_t as = H5Screate(H5S_SCALAR);
  hid_t at = H5Acreate2(loc, name, str, as, H5P_DEFAULT, H5P_DEFAULT);
  int bad = at < 0 || H5Awrite(at, str, text) < 0;
  if (at >= 0) H5Aclose(at);
  H5Sclose(as);
  H5Tclose(str);
  return bad ? -1 : 0;
}

/* A text as a scalar string dataset: unlike an attribute (64 KiB at most
 * in HDF5's compact storage), a dataset holds a scene of any size. */
static int string_dataset(hid_t loc, const char *name, const char *text)
{
  hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, strlen(text) + 1);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t ds = H5Dcreate2(loc, name, str, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  int bad = ds < 0 || H5Dwrite(ds, str, H5S_ALL, H5S_ALL, H5P_DEFAULT, text) < 0;
  if (ds >= 0) H5Dclose(ds);
  H5Sclose(sp);
  H5Tclose(str);
  return bad ? -1 : 0;
}

static int number_attribute(hid_t loc, const char *name, hid_t type, const void *v)
{
  hid_t as = H5Screate(H5S_SCALAR);
  hid_t at = H5Acreate2(loc, name, type, as, H5P_DEFAULT, H5P_DEFAULT);
  int bad = at < 0 || H5Awrite(at, type, v) < 0;
  if (at >= 0) H5Aclose(at);
  H5Sclose(as);
  return bad ? -1 : 0;
}

static int write_mesh(fdem_results *r, const fdem_model *m)
{
  hid_t g = H5Gcreate2(r->file, "mesh", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) return -1;
  for (int64_t n = 0; n < m->n_nodes; n++) r->buf[3 * n] = m->x0[n], r->buf[3 * n + 1] = m->y0[n], r->buf[3 * n + 2] = m->z0[n];
  int bad = write_2d(g, "nodes", H5T_NATIVE_DOUBLE, m->n_nodes, 3, r->buf);
  bad |= write_2d(g, "tets", H5T_NATIVE_INT64, m->n_tets, 4, m->tet);
  bad |= write_2d(g, "tet_region", H5T_NATIVE_INT32, m->n_tets, 1, m->tet_volume);
  bad |= write_2d(g, "tet_breakable", H5T_NATIVE_UINT8, m->n_tets, 1, m->tet_breakable);
  int64_t *faces = malloc((size_t)(3 * m->n_cracks + 1) * sizeof *faces);
  if (!faces) bad = 1;
  for (int64_t c = 0; faces && c < m->n_cracks; c++)
    for (int k = 0; k < 3; k++) faces[3 * c + k] = m->cracks[c].node[0][k];
  if (faces) bad |= write_2d(g, "crack_faces", H5T_NATIVE_INT64, m->n_cracks, 3, faces);
  free(faces);
  hid_t sg = H5Gcreate2(g, "surfaces", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (int s = 0; sg >= 0 && s < m->n_surfaces; s++) {
    int64_t n = m->surface_offset[s + 1] - m->surface_offset[s];
    int64_t *tri = malloc((size_t)(3 * n + 1) * sizeof *tri);
    if (!tri) {
      bad = 1;
      break;
    }
    for (int64_t f = 0; f < n; f++)
      for (int k = 0; k < 3; k++) tri[3 * f + k] = m->faces[m->surface_offset[s] + f].node[k];
    bad |= write_2d(sg, m->surface_names[s], H5T_NATIVE_INT64, n, 3, tri);
    free(tri);
  }
  if (sg >= 0) H5Gclose(sg);
  else bad = 1;
  H5Gclose(g);
  return bad ? -1 : 0;
}

/* The .xmf, naming only the snapshots already in the file; written to a
 * temporary name and renamed, so a reader never sees half of it. */
static int write_xmf(const fdem_results *r)
{
  char tmp[1200], path[1200];
  snprintf(tmp, sizeof tmp, "%s/.results.xmf.tmp", r->dir);
  snprintf(path, sizeof path, "%s/results.xmf", r->dir);
  FILE *f = fopen(tmp, "w");
  if (!f) return -1;
  fprintf(f, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n");
  for (int part = 0; part < 2; part++) {
    fprintf(f, "  <Grid Name=\"%s\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", part ? "cracks" : "solid");
    for (int i = 0; i < r->n_snapshots; i++) {
      const snapshot_info *s = &r->snaps[i];
      if (part == 1 && s->n_broken == 0) continue;
      char g[64];
      snprintf(g, sizeof g, "/snapshots/%06d", i);
      fprintf(f, "   <Grid Name=\"%s_%06d\" GridType=\"Uniform\">\n    <Time Value=\"%.9g\"/>\n", part ? "cracks" : "solid", i, s->time);
      if (part == 0)
        fprintf(f, "    <Topology TopologyType=\"Tetrahedron\" NumberOfElements=\"%lld\" NodesPerElement=\"4\">\n"
                   "     <DataItem Dimensions=\"%lld 4\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">results.h5:/mesh/tets</DataItem>\n"
                   "    </Topology>\n", (long long)r->n_tets, (long long)r->n_tets);
      else
        fprintf(f, "    <Topology TopologyType=\"Triangle\" NumberOfElements=\"%lld\" NodesPerElement=\"3\">\n"
                   "     <DataItem Dimensions=\"%lld 3\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">results.h5:%s/broken_faces</DataItem>\n"
                   "    </Topology>\n", (long long)s->n_broken, (long long)s->n_broken, g);
      fprintf(f, "    <Geometry GeometryType=\"XYZ\">\n"
                 "     <DataItem Dimensions=\"%lld 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">results.h5:%s/positions</DataItem>\n"
                 "    </Geometry>\n", (long long)r->n_nodes, g);
      if (part == 0) {
        const char *attrs[2] = {"displacement", "velocity"};
        for (int a = 0; a < 2; a++)
          fprintf(f, "    <Attribute Name=\"%s\" AttributeType=\"Vector\" Center=\"Node\">\n"
                     "     <DataItem Dimensions=\"%lld 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">results.h5:%s/%s</DataItem>\n"
                     "    </Attribute>\n", attrs[a], (long long)r->n_nodes, g, attrs[a]);
      } else {
        fprintf(f, "    <Attribute Name=\"mode\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
                   "     <DataItem Dimensions=\"%lld\" NumberType=\"Int\" Precision=\"1\" Format=\"HDF\">results.h5:%s/broken_mode</DataItem>\n"
                   "    </Attribute>\n", (long long)s->n_broken, g);
      }
      fprintf(f, "   </Grid>\n");
    }
    fprintf(f, "  </Grid>\n");
  }
  fprintf(f, " </Domain>\n</Xdmf>\n");
  int bad = ferror(f) != 0;
  bad |= fclose(f) != 0;
  if (bad || rename(tmp, path) != 0) {
    unlink(tmp);
    return -1;
  }
  return 0;
}

/* The writer and its scratch buffers (sized for the model), or NULL. */
static fdem_results *results_alloc(const char *dir, const fdem_sim *sim, int snapshot_capacity)
{
  const fdem_model *m = fdem_sim_model(sim);
  fdem_results *r = calloc(1, sizeof *r);
  if (!r) return NULL;
  snprintf(r->dir, sizeof r->dir, "%s", dir);
  snprintf(r->h5_path, sizeof r->h5_path, "%s/results.h5", dir);
  r->n_nodes = m->n_nodes, r->n_tets = m->n_tets, r->n_cracks = m->n_cracks;
  r->buf = malloc((size_t)(3 * r->n_nodes + 1) * sizeof *r->buf);
  r->ibuf = malloc((size_t)(3 * r->n_cracks + 1) * sizeof *r->ibuf);
  r->bbuf = malloc((size_t)r->n_cracks + 1);
  r->cap_snapshots = snapshot_capacity;
  r->snaps = snapshot_capacity ? malloc((size_t)snapshot_capacity * sizeof *r->snaps) : NULL;
  if (!r->buf || !r->ibuf || !r->bbuf || (snapshot_capacity && !r->snaps)) {
    fdem_results_close(r, NULL);
    return NULL;
  }
  return r;
}

fdem_status fdem_results_create(const char *dir, const fdem_sim *sim, fdem_results **out, fdem_error *err)
{
  *out = NULL;
  fdem_results *r = results_alloc(dir, sim, 0);
  if (!r) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  const fdem_model *m = fdem_sim_model(sim);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors become our messages, not stderr dumps */
  r->file = H5Fcreate(r->h5_path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (r->file < 0) {
    fdem_status st = h5_fail(err, "creating the file", r->h5_path);
    fdem_results_close(r, NULL);
    return st;
  }
  int bad = write_mesh(r, m);
  bad |= string_attribute(r->file, "fdem_version", FDEM_VERSION);
  bad |= create_table(r->file, "history", HISTORY_COLUMNS, history_columns);
  bad |= create_table(r->file, "events", EVENT_COLUMNS, event_columns);
  hid_t g = H5Gcreate2(r->file, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  bad |= g < 0;
  if (g >= 0) H5Gclose(g);
  bad |= H5Fflush(r->file, H5F_SCOPE_GLOBAL) < 0;
  bad |= write_xmf(r);
  if (bad) {
    fdem_status st = h5_fail(err, "writing the mesh", r->h5_path);
    fdem_results_close(r, NULL);
    return st;
  }
  *out = r;
  return FDEM_OK;
}

fdem_status fdem_results_scene(fdem_results *r, const char *scene_json, fdem_error *err)
{
  if (string_dataset(r->file, "scene", scene_json ? scene_json : "")) return h5_fail(err, "writing the scene", r->h5_path);
  return FDEM_OK;
}

fdem_status fdem_results_history(fdem_results *r, const fdem_status_report *rep, fdem_error *err)
{
  const fdem_energy *e = &rep->energy;
  double row[HISTORY_COLUMNS] = {(double)rep->step, rep->time, rep->dt, e->kinetic, e->strain, e->external_work,
                                 e->damping, e->fracture, e->balance_error, (double)rep->broken[0],
                                 (double)rep->broken[1], (double)rep->broken[2], rep->pressure, rep->volume,
                                 rep->mass, (double)rep->wet_cracks, e->contact, (double)rep->contacts,
                                 (double)rep->crack_elements_live};
  int bad = append_rows(r->file, "history", &r->history_rows, HISTORY_COLUMNS, 1, row);
  for (; !bad && r->events_written < rep->n_events;) {
    const fdem_fracture_event *ev = &rep->events[r->events_written];
    double erow[EVENT_COLUMNS] = {ev->time, (double)ev->step, (double)ev->element, ev->centroid[0], ev->centroid[1],
                                  ev->centroid[2], ev->area, (double)ev->mode, ev->energy};
    int64_t before = r->events_written;
    bad |= append_rows(r->file, "events", &r->events_written, EVENT_COLUMNS, 1, erow);
    if (r->events_written == before) break;
  }
  return bad ? h5_fail(err, "appending history", r->h5_path) : FDEM_OK;
}

fdem_status fdem_results_snapshot(fdem_results *r, const fdem_sim *sim, fdem_error *err)
{
  const fdem_model *m = fdem_sim_model(sim);
  fdem_status_report rep;
  fdem_sim_report(sim, &rep);
  if (r->n_snapshots == r->cap_snapshots) {
    int cap = r->cap_snapshots ? 2 * r->cap_snapshots : 32;
    snapshot_info *p = realloc(r->snaps, (size_t)cap * sizeof *p);
    if (!p) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
    r->snaps = p;
    r->cap_snapshots = cap;
  }
  char name[64];
  snprintf(name, sizeof name, "/snapshots/%06d", r->n_snapshots);
  hid_t g = H5Gcreate2(r->file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) return h5_fail(err, "creating a snapshot", r->h5_path);
  int bad = number_attribute(g, "time", H5T_NATIVE_DOUBLE, &rep.time);
  bad |= number_attribute(g, "step", H5T_NATIVE_INT64, &rep.step);
  const double *x[3] = {fdem_sim_positions(sim, 0), fdem_sim_positions(sim, 1), fdem_sim_positions(sim, 2)};
  const double *x0[3] = {m->x0, m->y0, m->z0};
  for (int64_t n = 0; n < r->n_nodes; n++)
    for (int d = 0; d < 3; d++) r->buf[3 * n + d] = x[d][n];
  bad |= write_2d(g, "positions", H5T_NATIVE_DOUBLE, r->n_nodes, 3, r->buf);
  for (int64_t n = 0; n < r->n_nodes; n++)
    for (int d = 0; d < 3; d++) r->buf[3 * n + d] = x[d][n] - x0[d][n];
  bad |= write_2d(g, "displacement", H5T_NATIVE_DOUBLE, r->n_nodes, 3, r->buf);
  for (int d = 0; d < 3; d++) x[d] = fdem_sim_velocities(sim, d);
  for (int64_t n = 0; n < r->n_nodes; n++)
    for (int d = 0; d < 3; d++) r->buf[3 * n + d] = x[d][n];
  bad |= write_2d(g, "velocity", H5T_NATIVE_DOUBLE, r->n_nodes, 3, r->buf);
  for (int64_t c = 0; c < r->n_cracks; c++) r->buf[c] = fdem_sim_crack_damage(sim, c);
  bad |= write_2d(g, "crack_damage", H5T_NATIVE_DOUBLE, r->n_cracks, 1, r->buf);
  /* Broken faces as their own triangle set, with the mode of each break:
   * the initial cracks first (mode 3, time 0), then the breaks in order. */
  int64_t nb = 0;
  for (int64_t c = 0; c < r->n_cracks; c++) {
    if (!m->cracks[c].open) continue;
    for (int k = 0; k < 3; k++) r->ibuf[3 * nb + k] = m->cracks[c].node[0][k];
    r->buf[nb] = 0;
    r->bbuf[nb++] = 3;
  }
  for (int64_t i = 0; i < rep.n_events; i++) {
    int64_t c = rep.events[i].element;
    for (int k = 0; k < 3; k++) r->ibuf[3 * nb + k] = m->cracks[c].node[0][k];
    r->buf[nb] = rep.events[i].time;
    r->bbuf[nb++] = (uint8_t)rep.events[i].mode;
  }
  bad |= write_2d(g, "broken_faces", H5T_NATIVE_INT64, nb, 3, r->ibuf);
  bad |= write_2d(g, "broken_mode", H5T_NATIVE_UINT8, nb, 1, r->bbuf);
  bad |= write_2d(g, "broken_time", H5T_NATIVE_DOUBLE, nb, 1, r->buf);
  H5Gclose(g);
  bad |= H5Fflush(r->file, H5F_SCOPE_GLOBAL) < 0;
  if (bad) return h5_fail(err, "writing a snapshot", r->h5_path);
  r->snaps[r->n_snapshots++] = (snapshot_info){rep.time, rep.step, nb};
  if (write_xmf(r)) return fdem_fail(err, FDEM_ERR_IO, "%s/results.xmf: cannot write", r->dir);
  return FDEM_OK;
}

void fdem_results_get_counts(const fdem_results *r, fdem_results_counts *out)
{
  out->snapshots = r->n_snapshots;
  out->history_rows = r->history_rows;
  out->events = r->events_written;
}

static int shrink_table(hid_t f, const char *name, int cols, int64_t rows)
{
  hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
  if (ds < 0) return -1;
  hsize_t d[2] = {(hsize_t)rows, (hsize_t)cols};
  int bad = H5Dset_extent(ds, d) < 0;
  H5Dclose(ds);
  return bad ? -1 : 0;
}

fdem_status fdem_results_reopen(const char *dir, const fdem_sim *sim, const fdem_results_counts *keep,
                                fdem_results **out, fdem_error *err)
{
  *out = NULL;
  fdem_results *r = results_alloc(dir, sim, (int)keep->snapshots + 32);
  if (!r) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  r->file = H5Fopen(r->h5_path, H5F_ACC_RDWR, H5P_DEFAULT);
  if (r->file < 0) {
    fdem_status st = h5_fail(err, "reopening the file", r->h5_path);
    fdem_results_close(r, NULL);
    return st;
  }
  int bad = shrink_table(r->file, "history", HISTORY_COLUMNS, keep->history_rows);
  bad |= shrink_table(r->file, "events", EVENT_COLUMNS, keep->events);
  r->history_rows = keep->history_rows;
  r->events_written = keep->events;
  /* Snapshots past the checkpoint are dropped; the kept ones are listed again. */
  for (int i = 0;; i++) {
    char name[64];
    snprintf(name, sizeof name, "/snapshots/%06d", i);
    if (H5Lexists(r->file, name, H5P_DEFAULT) <= 0) break;
    if (i >= keep->snapshots) {
      bad |= H5Ldelete(r->file, name, H5P_DEFAULT) < 0;
      continue;
    }
    hid_t g = H5Gopen2(r->file, name, H5P_DEFAULT);
    snapshot_info si = {0};
    hid_t a = H5Aopen(g, "time", H5P_DEFAULT);
    bad |= a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, &si.time) < 0;
    if (a >= 0) H5Aclose(a);
    a = H5Aopen(g, "step", H5P_DEFAULT);
    bad |= a < 0 || H5Aread(a, H5T_NATIVE_INT64, &si.step) < 0;
    if (a >= 0) H5Aclose(a);
    hid_t ds = H5Dopen2(g, "broken_faces", H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    hsize_t d[2] = {0, 0};
    H5Sget_simple_extent_dims(sp, d, NULL);
    si.n_broken = (int64_t)d[0];
    H5Sclose(sp);
    H5Dclose(ds);
    H5Gclose(g);
    r->snaps[r->n_snapshots++] = si;
  }
  if (r->n_snapshots != keep->snapshots) bad = 1;
  if (H5Aexists(r->file, "snapshots") > 0) H5Adelete(r->file, "snapshots");
  bad |= H5Fflush(r->file, H5F_SCOPE_GLOBAL) < 0 || write_xmf(r);
  if (bad) {
    fdem_status st = h5_fail(err, "rewinding the file to the checkpoint", r->h5_path);
    fdem_results_close(r, NULL);
    return st;
  }
  *out = r;
  return FDEM_OK;
}

fdem_status fdem_results_close(fdem_results *r, fdem_error *err)
{
  if (!r) return FDEM_OK;
  int bad = 0;
  if (r->file > 0) {
    int64_t n = r->n_snapshots;
    bad |= number_attribute(r->file, "snapshots", H5T_NATIVE_INT64, &n);
    bad |= H5Fclose(r->file) < 0;
  }
  fdem_status st = bad && err ? h5_fail(err, "closing", r->h5_path) : FDEM_OK;
  free(r->snaps);
  free(r->buf);
  free(r->ibuf);
  free(r->bbuf);
  free(r);
  return st;
}
