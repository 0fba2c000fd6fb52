/* libFuzzer target: any bytes through the scene loader (JSON syntax, UTF-8,
 * schema, cross-field rules, limits). It must never crash, leak or read out
 * of bounds, and must either load a scene or say why not. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fdem/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  fdem_scene scene;
  fdem_diagnostics diag = {0};
  fdem_limits lim = fdem_limits_default();
  fdem_status st = fdem_scene_load(&scene, (const char *)data, size, NULL, &lim, &diag);
  if (st == FDEM_OK) fdem_scene_free(&scene);
  else if (diag.count == 0) abort(); /* a refusal must name its reason */
  fdem_diagnostics_free(&diag);
  return 0;
}
