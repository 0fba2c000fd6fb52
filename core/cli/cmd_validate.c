#include <stdio.h>

#include "cli.h"

void usage_validate(FILE *out)
{
  fprintf(out, "usage: fdem validate SCENE.json...\n\n"
               "Checks each scene against api/scene.schema.json and the rules between fields.\n"
               "Prints 'SCENE: ok' or every problem as 'JSON-POINTER: message'.\n"
               "exit: 0 all valid, 2 some scene invalid, 4 unreadable file.\n");
}

int cmd_validate(int argc, char **argv)
{
  if (argc < 1) {
    usage_validate(stderr);
    return 1;
  }
  int worst = 0;
  for (int i = 0; i < argc; i++) {
    fdem_scene s;
    int rc = cli_load_scene(argv[i], &s);
    if (rc == 0) {
      printf("%s: ok\n", argv[i]);
      fdem_scene_free(&s);
    }
    if (rc > worst) worst = rc;
  }
  return worst;
}
