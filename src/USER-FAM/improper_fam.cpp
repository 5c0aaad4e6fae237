/* ----------------------------------------------------------------------
   FAM for LAMMPS: improper_style fam.  See docs/styles/improper_fam.md.

   Improper c a b d (centre FIRST).  E = sum_t S(x_t) 1/2 k_p (cos xi_t - cos xi0_t)^2
   over the three terms of fam_geometry.h (t=0: out-of-plane d, plane a-c-b;
   t=1: out-of-plane b, plane a-c-d; t=2: out-of-plane a, plane b-c-d) with
   u = x_p - x_c, v = x_q - x_c, w = x_o - x_c, A = u x v, x_t = |A|^2/(u^2 v^2),
   cos xi = |A x w|/(|A||w|) >= 0.  At cos xi = 0 (cusp) the cos xi part of the
   gradient uses the zero subgradient.
------------------------------------------------------------------------- */

#include "improper_fam.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fam_geometry.h"
#include "fix_fam_reference.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FAMGeom;

/* ---------------------------------------------------------------------- */

ImproperFAM::ImproperFAM(LAMMPS *lmp) : Improper(lmp), k_p(nullptr), fixref(nullptr)
{
  writedata = 1;
}

/* ---------------------------------------------------------------------- */

ImproperFAM::~ImproperFAM()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(k_p);
  }
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::compute(int eflag, int vflag)
{
  int ia[4], n, type;
  double del[4][3], dsq[4], ff[4][3];
  double A[3], P[3], gA[3], gw[3], Gu[3], Gv[3], t1[3];
  double eimproper;

  eimproper = 0.0;
  ev_init(eflag, vflag);

  fixref->ensure_list(FixFAMReference::IMPROPER);

  double **x = atom->x;
  double **f = atom->f;
  tagint *tag = atom->tag;
  int **improperlist = neighbor->improperlist;
  int nimproperlist = neighbor->nimproperlist;
  int nlocal = atom->nlocal;
  int newton_bond = force->newton_bond;

  for (n = 0; n < nimproperlist; n++) {
    ia[0] = improperlist[n][0];
    ia[1] = improperlist[n][1];
    ia[2] = improperlist[n][2];
    ia[3] = improperlist[n][3];
    type = improperlist[n][4];
    const double kp = k_p[type];

    // bonds from the centre c = ia[0] to a, b, d
    for (int j = 1; j < 4; j++) {
      sub3(x[ia[j]], x[ia[0]], del[j]);
      dsq[j] = lensq3(del[j]);
      if (dsq[j] == 0.0)
        error->one(FLERR,
                   "Improper_style fam: coincident atoms in improper {} {} {} {} at step {}",
                   tag[ia[0]], tag[ia[1]], tag[ia[2]], tag[ia[3]], update->ntimestep);
    }
    for (int j = 0; j < 4; j++) ff[j][0] = ff[j][1] = ff[j][2] = 0.0;

    double *ref = fixref->list_ref(FixFAMReference::IMPROPER, n);
    double c0v[3] = {ref[0], ref[1], ref[2]};
    bool newref = false;
    double e = 0.0;
    bool any = false;

    for (int t = 0; t < 3; t++) {
      int p, q, o;
      improper_term_atoms(t, p, q, o);
      const double *u = del[p], *v = del[q], *w = del[o];
      const double usq = dsq[p], vsq = dsq[q], wsq = dsq[o];

      cross3(u, v, A);
      const double Asq = lensq3(A);
      // fast path: in-plane tee angle inside [10, 170] deg -> S = 1, dS = 0
      const bool full = tee_full(Asq, usq, vsq);
      double S = 1.0, dS = 0.0, xs = 0.0, iuv = 0.0;
      if (!full) {
        S = tee_switch(Asq, usq, vsq, iuv, xs, dS);
        if (S <= 0.0) continue;    // (near-)collinear in-plane tee: term switched off
      }
      if (!(Asq * wsq > 0.0)) continue;    // only reachable by under/overflow: switched off
      any = true;

      cross3(A, w, P);
      const double Psq = lensq3(P);
      const double iAw = 1.0 / (Asq * wsq);
      const double cx = sqrt(Psq * iAw);
      if (c0v[t] == FAM_UNSET) {
        c0v[t] = cx;
        newref = true;
      }

      const double dc = cx - c0v[t];
      const double V = 0.5 * kp * dc * dc;
      const double pref = S * kp * dc;

      // d cx/dA = (w x P)/(|P||A||w|) - cx A/|A|^2 ; d cx/dw = (P x A)/(|P||A||w|) - cx w/|w|^2
      // (|P||A||w| = cx |A|^2 |w|^2; zero subgradient at |P| = 0)
      if (Psq > 0.0) {
        const double piPAw = pref * iAw / cx;
        double wP[3], PA[3];
        cross3(w, P, wP);
        cross3(P, A, PA);
        const double ca = pref * cx * iAw * wsq, cw = pref * cx * iAw * Asq;
        for (int d = 0; d < 3; d++) {
          gA[d] = piPAw * wP[d] - ca * A[d];
          gw[d] = piPAw * PA[d] - cw * w[d];
        }
      } else {
        for (int d = 0; d < 3; d++) gA[d] = gw[d] = 0.0;
      }
      double es = 0.0;
      if (!full) {
        es = 2.0 * V * dS;    // 2 dE/dx_t
        for (int d = 0; d < 3; d++) gA[d] += es * iuv * A[d];
      }

      // dE/du = v x gA - es x_t u/u^2 ; dE/dv = gA x u - es x_t v/v^2
      cross3(v, gA, Gu);
      cross3(gA, u, Gv);
      if (!full) {
        const double hu = es * xs / usq, hv = es * xs / vsq;
        for (int d = 0; d < 3; d++) {
          Gu[d] -= hu * u[d];
          Gv[d] -= hv * v[d];
        }
      }
      for (int d = 0; d < 3; d++) {
        ff[p][d] -= Gu[d];
        ff[q][d] -= Gv[d];
        ff[o][d] -= gw[d];
        ff[0][d] += Gu[d] + Gv[d] + gw[d];
      }
      e += S * V;
    }

    if (newref) fixref->capture(FixFAMReference::IMPROPER, n, c0v);
    if (!any) continue;

    if (eflag) eimproper = e;

    for (int j = 0; j < 4; j++) {
      if (newton_bond || ia[j] < nlocal) {
        f[ia[j]][0] += ff[j][0];
        f[ia[j]][1] += ff[j][1];
        f[ia[j]][2] += ff[j][2];
      }
    }

    // LAMMPS virial convention: vb1 = x1 - x2, vb2 = x3 - x2, vb3 = x4 - x3
    if (evflag) {
      for (int d = 0; d < 3; d++) t1[d] = del[3][d] - del[2][d];
      ev_tally(ia[0], ia[1], ia[2], ia[3], nlocal, newton_bond, eimproper, ff[0], ff[2], ff[3],
               -del[1][0], -del[1][1], -del[1][2], del[2][0] - del[1][0], del[2][1] - del[1][1],
               del[2][2] - del[1][2], t1[0], t1[1], t1[2]);
    }
  }
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::allocate()
{
  allocated = 1;
  const int np1 = atom->nimpropertypes + 1;
  memory->create(k_p, np1, "improper:k_p");
  memory->create(setflag, np1, "improper:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   improper_coeff T k_p
------------------------------------------------------------------------- */

void ImproperFAM::coeff(int narg, char **arg)
{
  if (narg != 2)
    error->all(FLERR,
               "Incorrect args for improper coefficients: improper_style fam expects 1 value "
               "(k_p) after the improper type, got {}",
               narg - 1);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nimpropertypes, ilo, ihi, error);
  double k_one = utils::numeric(FLERR, arg[1], false, lmp);
  if (k_one < 0.0)
    error->all(FLERR, "Incorrect args for improper coefficients: improper_style fam k_p = {} < 0",
               k_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    k_p[i] = k_one;
    setflag[i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Incorrect args for improper coefficients: improper_style fam: no types");
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::init()
{
  if (atom->nimpropertypes) {
    if (!allocated)
      error->all(FLERR,
                 "Improper coeffs for improper_style fam are not set (need improper_coeff T k_p)");
    for (int i = 1; i <= atom->nimpropertypes; i++)
      if (setflag[i] == 0)
        error->all(FLERR, "Improper coeffs for improper_style fam are not set for improper type {}",
                   i);
  }
  Improper::init();
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::init_style()
{
  fixref = FixFAMReference::get_instance(lmp);
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::write_restart(FILE *fp)
{
  fwrite(&k_p[1], sizeof(double), atom->nimpropertypes, fp);
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::read_restart(FILE *fp)
{
  allocate();
  if (comm->me == 0)
    utils::sfread(FLERR, &k_p[1], sizeof(double), atom->nimpropertypes, fp, nullptr, error);
  MPI_Bcast(&k_p[1], atom->nimpropertypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->nimpropertypes; i++) setflag[i] = 1;
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->nimpropertypes; i++) fprintf(fp, "%d %.15g\n", i, k_p[i]);
}

/* ---------------------------------------------------------------------- */

void *ImproperFAM::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "k_p") == 0) return (void *) k_p;
  return nullptr;
}
