/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: the plugin interface of LAMMPS (PLUGIN package).

   The PyPI wheel ships no lammpsplugin.h, so the struct and entry point
   are declared here as the LAMMPS developer guide documents them
   ("Writing plugins"); the layout matches LAMMPS since 2021.
------------------------------------------------------------------------- */

#ifndef FAM_LAMMPSPLUGIN_H
#define FAM_LAMMPSPLUGIN_H

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
typedef void (*lammpsplugin_initfunc)(void *, void *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
