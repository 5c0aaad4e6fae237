/* ----------------------------------------------------------------------
   FAM for LAMMPS: angle_style fam.  See docs/styles/angle_fam.md.
------------------------------------------------------------------------- */

#include "angle_fam.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fam_every.h"
#include "fam_geometry.h"
#include "fix_fam_reference.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static constexpr double FAM_PI = 3.14159265358979323846;

/* ---------------------------------------------------------------------- */

AngleFAM::AngleFAM(LAMMPS *lmp) : Angle(lmp), k_b(nullptr), k_ub(nullptr), fixref(nullptr), every(1)
{
  writedata = 1;
}

/* ---------------------------------------------------------------------- */

AngleFAM::~AngleFAM()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(k_b);
    memory->destroy(k_ub);
  }
}

/* ---------------------------------------------------------------------- */

// the interaction loop; SCALED: multiply the forces by w (every K, fam_every.h)
template <bool SCALED> void AngleFAM::eval(int eflag, double w)
{
  int i1, i2, i3, n, type;
  double delx1, dely1, delz1, delx2, dely2, delz2, del3x, del3y, del3z;
  double eangle, f1[3], f3[3];
  double rsq1, rsq2, r1, r2, r13, c, c0, r0, dc, s12, a11, a12, a22, dr, fub;

  eangle = 0.0;

  fixref->ensure_list(FAMKinds::ANGLE);
  const double *lvals = fixref->list_vals(FAMKinds::ANGLE);

  double **x = atom->x;
  double **f = atom->f;
  tagint *tag = atom->tag;
  int **anglelist = neighbor->anglelist;
  int nanglelist = neighbor->nanglelist;
  int nlocal = atom->nlocal;
  int newton_bond = force->newton_bond;

  for (n = 0; n < nanglelist; n++) {
    i1 = anglelist[n][0];
    i2 = anglelist[n][1];
    i3 = anglelist[n][2];
    type = anglelist[n][3];

    // bonds 2->1 and 2->3, outer pair 1->3
    delx1 = x[i1][0] - x[i2][0];
    dely1 = x[i1][1] - x[i2][1];
    delz1 = x[i1][2] - x[i2][2];
    delx2 = x[i3][0] - x[i2][0];
    dely2 = x[i3][1] - x[i2][1];
    delz2 = x[i3][2] - x[i2][2];
    del3x = delx2 - delx1;
    del3y = dely2 - dely1;
    del3z = delz2 - delz1;

    rsq1 = delx1 * delx1 + dely1 * dely1 + delz1 * delz1;
    rsq2 = delx2 * delx2 + dely2 * dely2 + delz2 * delz2;
    if (rsq1 == 0.0 || rsq2 == 0.0)
      error->one(FLERR, "Angle_style fam: coincident atoms in angle {} {} {} at step {}",
                 tag[i1], tag[i2], tag[i3], update->ntimestep);
    r1 = sqrt(rsq1);
    r2 = sqrt(rsq2);
    s12 = 1.0 / (r1 * r2);
    c = (delx1 * delx2 + dely1 * dely2 + delz1 * delz2) * s12;
    r13 = sqrt(del3x * del3x + del3y * del3y + del3z * del3z);

    // per-interaction references; capture unset ones from this geometry
    const double *ref = lvals + (bigint) n * FixFAMReference::NVAL[FAMKinds::ANGLE];
    c0 = ref[0];
    r0 = ref[1];
    if (c0 == FAM_UNSET || r0 == FAM_UNSET) {
      if (c0 == FAM_UNSET) c0 = c;
      if (r0 == FAM_UNSET) r0 = r13;
      const double vals[2] = {c0, r0};
      fixref->capture(FAMKinds::ANGLE, n, vals);
    }

    // bending: E = 1/2 k_b (c - c0)^2, dE/dc = k_b (c - c0)
    dc = c - c0;
    const double de = k_b[type] * dc;
    a11 = de * c / rsq1;
    a12 = -de * s12;
    a22 = de * c / rsq2;
    f1[0] = a11 * delx1 + a12 * delx2;
    f1[1] = a11 * dely1 + a12 * dely2;
    f1[2] = a11 * delz1 + a12 * delz2;
    f3[0] = a22 * delx2 + a12 * delx1;
    f3[1] = a22 * dely2 + a12 * dely1;
    f3[2] = a22 * delz2 + a12 * delz1;

    // Urey-Bradley: E = 1/2 k_ub (r13 - r0)^2 (zero force at r13 = 0: direction undefined)
    dr = r13 - r0;
    fub = (r13 > 0.0) ? -k_ub[type] * dr / r13 : 0.0;
    f3[0] += fub * del3x;
    f3[1] += fub * del3y;
    f3[2] += fub * del3z;
    f1[0] -= fub * del3x;
    f1[1] -= fub * del3y;
    f1[2] -= fub * del3z;

    if (SCALED)
      for (int d = 0; d < 3; d++) {
        f1[d] *= w;
        f3[d] *= w;
      }

    if (eflag) eangle = 0.5 * k_b[type] * dc * dc + 0.5 * k_ub[type] * dr * dr;

    if (newton_bond || i1 < nlocal) {
      f[i1][0] += f1[0];
      f[i1][1] += f1[1];
      f[i1][2] += f1[2];
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] -= f1[0] + f3[0];
      f[i2][1] -= f1[1] + f3[1];
      f[i2][2] -= f1[2] + f3[2];
    }
    if (newton_bond || i3 < nlocal) {
      f[i3][0] += f3[0];
      f[i3][1] += f3[1];
      f[i3][2] += f3[2];
    }

    if (evflag)
      ev_tally(i1, i2, i3, nlocal, newton_bond, eangle, f1, f3, delx1, dely1, delz1, delx2, dely2,
               delz2);
  }
}

/* ---------------------------------------------------------------------- */

void AngleFAM::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  FAMEvery::dispatch(every, update->ntimestep, evflag,
                     [&](auto scaled, double w) { eval<decltype(scaled)::value>(eflag, w); });
}

/* ---------------------------------------------------------------------- */

void AngleFAM::allocate()
{
  allocated = 1;
  const int np1 = atom->nangletypes + 1;
  memory->create(k_b, np1, "angle:k_b");
  memory->create(k_ub, np1, "angle:k_ub");
  memory->create(setflag, np1, "angle:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   angle_style fam [every K] (fam_every.h)
------------------------------------------------------------------------- */

void AngleFAM::settings(int narg, char **arg)
{
  every = FAMEvery::parse(lmp, "angle_style fam", narg, arg);
}

/* ----------------------------------------------------------------------
   angle_coeff T k_b k_ub
------------------------------------------------------------------------- */

void AngleFAM::coeff(int narg, char **arg)
{
  if (narg != 3)
    error->all(FLERR,
               "Incorrect args for angle coefficients: angle_style fam expects 2 values "
               "(k_b k_ub) after the angle type, got {}",
               narg - 1);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nangletypes, ilo, ihi, error);

  double kb_one = utils::numeric(FLERR, arg[1], false, lmp);
  double kub_one = utils::numeric(FLERR, arg[2], false, lmp);
  if (kb_one < 0.0)
    error->all(FLERR, "Incorrect args for angle coefficients: angle_style fam k_b = {} < 0",
               kb_one);
  if (kub_one < 0.0)
    error->all(FLERR, "Incorrect args for angle coefficients: angle_style fam k_ub = {} < 0",
               kub_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    k_b[i] = kb_one;
    k_ub[i] = kub_one;
    setflag[i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Incorrect args for angle coefficients: angle_style fam: no types");
}

/* ---------------------------------------------------------------------- */

void AngleFAM::init()
{
  if (atom->nangletypes) {
    if (!allocated)
      error->all(FLERR,
                 "Angle coeffs for angle_style fam are not set (need angle_coeff T k_b k_ub)");
    for (int i = 1; i <= atom->nangletypes; i++)
      if (setflag[i] == 0)
        error->all(FLERR, "Angle coeffs for angle_style fam are not set for angle type {}", i);
  }
  Angle::init();
}

/* ---------------------------------------------------------------------- */

void AngleFAM::init_style()
{
  fixref = FixFAMReference::get_instance(lmp);
  FAMEvery::check_integrator(lmp, "angle_style fam", every);
}

/* ----------------------------------------------------------------------
   references are per interaction, not per type: no meaningful per-type value
------------------------------------------------------------------------- */

double AngleFAM::equilibrium_angle(int /*i*/)
{
  return FAM_PI;
}

/* ---------------------------------------------------------------------- */

void AngleFAM::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  fwrite(&k_b[1], sizeof(double), atom->nangletypes, fp);
  fwrite(&k_ub[1], sizeof(double), atom->nangletypes, fp);
}

/* ---------------------------------------------------------------------- */

void AngleFAM::read_restart(FILE *fp)
{
  allocate();
  read_restart_settings(fp);
  if (comm->me == 0) {
    utils::sfread(FLERR, &k_b[1], sizeof(double), atom->nangletypes, fp, nullptr, error);
    utils::sfread(FLERR, &k_ub[1], sizeof(double), atom->nangletypes, fp, nullptr, error);
  }
  MPI_Bcast(&k_b[1], atom->nangletypes, MPI_DOUBLE, 0, world);
  MPI_Bcast(&k_ub[1], atom->nangletypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->nangletypes; i++) setflag[i] = 1;
}

/* ----------------------------------------------------------------------
   the style settings (every K) in restart files
------------------------------------------------------------------------- */

void AngleFAM::write_restart_settings(FILE *fp)
{
  FAMEvery::write_restart(fp, every);
}

void AngleFAM::read_restart_settings(FILE *fp)
{
  FAMEvery::read_restart(lmp, fp, every);
}

/* ---------------------------------------------------------------------- */

void AngleFAM::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->nangletypes; i++) fprintf(fp, "%d %.15g %.15g\n", i, k_b[i], k_ub[i]);
}

/* ----------------------------------------------------------------------
   energy of one angle with its stored references (0 if not yet captured)
------------------------------------------------------------------------- */

double AngleFAM::single(int type, int i1, int i2, int i3)
{
  if (!fixref) return 0.0;
  double **x = atom->x;
  const int atoms[3] = {i1, i2, i3};
  const double *ref = fixref->find_ref(FAMKinds::ANGLE, atoms);
  if (!ref || ref[0] == FAM_UNSET || ref[1] == FAM_UNSET) return 0.0;

  double c, r13;
  if (!FAMGeom::angle_reference(x[i1], x[i2], x[i3], c, r13)) return 0.0;
  const double dc = c - ref[0];
  const double dr = r13 - ref[1];
  return 0.5 * k_b[type] * dc * dc + 0.5 * k_ub[type] * dr * dr;
}

/* ---------------------------------------------------------------------- */

void *AngleFAM::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "k_b") == 0) return (void *) k_b;
  if (strcmp(str, "k_ub") == 0) return (void *) k_ub;
  return nullptr;
}
