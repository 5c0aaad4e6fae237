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
  // Shared-quantity kernel.  With r_j = x_j - x_c (j = 1, 2, 3 for a, b, d), the three
  // planes have normals A0 = r1 x r2 (t=0), A1 = r1 x r3 (t=1), A2 = r2 x r3 (t=2), and
  // A_t.w_t = +-T with T = r1.(r2 x r3) for every t.  With q_t = sin^2 xi_t = T^2/(|A_t|^2 w_t^2)
  // and cos xi_t = sqrt(1 - q_t),
  //   d cos xi_t = -1/(2 cos xi_t) [2 T dT/(|A_t|^2 w_t^2) - q_t (d|A_t|^2/|A_t|^2 + dw_t^2/w_t^2)]
  // so the gradient of the whole improper is  dE/dr_i = a (dT/dr_i) + sum_j M_ij r_j
  // (dT/dr1 = A2, dT/dr2 = -A1, dT/dr3 = A0; |A_pq|^2 = r_p^2 r_q^2 - (r_p.r_q)^2), one scalar
  // a and a symmetric 3x3 M collected from the three terms.  cos xi itself is computed as
  // |A x w|/(|A||w|) with the expressions of FAMGeom::inversion_term_reference (bit-identical
  // captured references).  Where cos^2 xi < COS2_DIRECT the T form loses digits (it divides
  // an O(cos xi) difference by cos xi), so such a term uses the direct gradient through
  // P = A x w (zero subgradient at P = 0).
  static constexpr double COS2_DIRECT = 1.0e-2;

  int i0, i1, i2, i3, type;
  double r[4][3], dsq[4], A[3][3], ff[4][3];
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

  // term t: in-plane p, q, out-of-plane o (positions in c a b d); pair index = t
  static constexpr int TP[3] = {1, 1, 2}, TQ[3] = {2, 3, 3}, TO[3] = {3, 2, 1};

  for (int n = 0; n < nimproperlist; n++) {
    i0 = improperlist[n][0];
    i1 = improperlist[n][1];
    i2 = improperlist[n][2];
    i3 = improperlist[n][3];
    type = improperlist[n][4];
    const double kp = k_p[type];

    // bonds from the centre c to a, b, d
    sub3(x[i1], x[i0], r[1]);
    sub3(x[i2], x[i0], r[2]);
    sub3(x[i3], x[i0], r[3]);
    dsq[1] = lensq3(r[1]);
    dsq[2] = lensq3(r[2]);
    dsq[3] = lensq3(r[3]);
    if (dsq[1] == 0.0 || dsq[2] == 0.0 || dsq[3] == 0.0)
      error->one(FLERR, "Improper_style fam: coincident atoms in improper {} {} {} {} at step {}",
                 tag[i0], tag[i1], tag[i2], tag[i3], update->ntimestep);

    cross3(r[1], r[2], A[0]);
    cross3(r[1], r[3], A[1]);
    cross3(r[2], r[3], A[2]);
    const double T = dot3(r[1], A[2]);
    const double T2 = T * T;

    double *ref = fixref->list_ref(FixFAMReference::IMPROPER, n);
    double c0v[3] = {ref[0], ref[1], ref[2]};
    bool newref = false;
    double e = 0.0;
    bool any = false, direct = false;

    // gradient coefficients: a (of dT), b[t] (of |A_t|^2), g[j] (of r_j^2)
    double a = 0.0, b[3] = {0.0, 0.0, 0.0}, g[4] = {0.0, 0.0, 0.0, 0.0};

    for (int t = 0; t < 3; t++) {
      const int p = TP[t], q = TQ[t], o = TO[t];
      const double usq = dsq[p], vsq = dsq[q], wsq = dsq[o];
      const double *At = A[t];
      const double Asq = lensq3(At);
      // fast path: in-plane tee angle inside [10, 170] deg -> S = 1, dS = 0
      const bool full = tee_full(Asq, usq, vsq);
      double S = 1.0, dS = 0.0, xs = 0.0, iuv = 0.0;
      if (!full) {
        S = tee_switch(Asq, usq, vsq, iuv, xs, dS);
        if (S <= 0.0) continue;    // (near-)collinear in-plane tee: term switched off
      }
      if (!(Asq * wsq > 0.0)) continue;    // only reachable by under/overflow: switched off
      any = true;

      double P[3];
      const double *w = r[o];
      cross3(At, w, P);
      const double Psq = lensq3(P);
      const double iAw = 1.0 / (Asq * wsq);
      const double c2 = Psq * iAw;
      const double cx = sqrt(c2);
      if (c0v[t] == FAM_UNSET) {
        c0v[t] = cx;
        newref = true;
      }

      const double dc = cx - c0v[t];
      const double V = 0.5 * kp * dc * dc;
      const double pref = S * kp * dc;
      e += S * V;

      if (c2 >= COS2_DIRECT) {
        // T form: dE = hc [2 T iAw dT - sq (d|A|^2/|A|^2 + dw^2/w^2)], hc = -pref/(2 cx)
        const double hc = -0.5 * pref / cx;
        const double hq = hc * T2 * iAw;    // hc sin^2 xi
        a += 2.0 * hc * T * iAw;
        b[t] -= hq / Asq;
        g[o] -= hq / wsq;
      } else if (Psq > 0.0) {
        // direct: d cx/dA = (w x P)/(cx |A|^2 |w|^2) - cx A/|A|^2, d cx/dw = (P x A)/(...) - cx w/|w|^2
        if (!direct) {
          direct = true;
          for (int j = 0; j < 4; j++) ff[j][0] = ff[j][1] = ff[j][2] = 0.0;
        }
        const double *u = r[p], *v = r[q];
        const double piPAw = pref * iAw / cx;
        double wP[3], PA[3], gA[3], gw[3], Gu[3], Gv[3];
        cross3(w, P, wP);
        cross3(P, At, PA);
        const double ca = pref * cx * iAw * wsq, cw = pref * cx * iAw * Asq;
        for (int d = 0; d < 3; d++) {
          gA[d] = piPAw * wP[d] - ca * At[d];
          gw[d] = piPAw * PA[d] - cw * w[d];
        }
        // dE/du = v x gA ; dE/dv = gA x u (A = u x v)
        cross3(v, gA, Gu);
        cross3(gA, u, Gv);
        for (int d = 0; d < 3; d++) {
          ff[p][d] -= Gu[d];
          ff[q][d] -= Gv[d];
          ff[o][d] -= gw[d];
        }
      }    // else cos xi = 0: zero subgradient of the cos xi part

      if (!full) {
        // switch: d(S V) = V dS [iuv d|A|^2 - x (du^2/u^2 + dv^2/v^2)]
        const double es = V * dS;
        b[t] += es * iuv;
        g[p] -= es * xs / usq;
        g[q] -= es * xs / vsq;
      }
    }

    if (newref) fixref->capture(FixFAMReference::IMPROPER, n, c0v);
    if (!any) continue;

    // assemble: d|A_pq|^2/dr_p = 2 r_q^2 r_p - 2 (r_p.r_q) r_q ; dr_j^2/dr_j = 2 r_j
    const double d12 = dot3(r[1], r[2]), d13 = dot3(r[1], r[3]), d23 = dot3(r[2], r[3]);
    const double M11 = 2.0 * (g[1] + b[0] * dsq[2] + b[1] * dsq[3]);
    const double M22 = 2.0 * (g[2] + b[0] * dsq[1] + b[2] * dsq[3]);
    const double M33 = 2.0 * (g[3] + b[1] * dsq[1] + b[2] * dsq[2]);
    const double M12 = -2.0 * b[0] * d12, M13 = -2.0 * b[1] * d13, M23 = -2.0 * b[2] * d23;
    double G1[3], G2[3], G3[3];
    for (int d = 0; d < 3; d++) {
      G1[d] = a * A[2][d] + M11 * r[1][d] + M12 * r[2][d] + M13 * r[3][d];
      G2[d] = -a * A[1][d] + M12 * r[1][d] + M22 * r[2][d] + M23 * r[3][d];
      G3[d] = a * A[0][d] + M13 * r[1][d] + M23 * r[2][d] + M33 * r[3][d];
    }
    if (direct) {
      for (int d = 0; d < 3; d++) {
        ff[1][d] -= G1[d];
        ff[2][d] -= G2[d];
        ff[3][d] -= G3[d];
        ff[0][d] = -(ff[1][d] + ff[2][d] + ff[3][d]);
      }
    } else {
      for (int d = 0; d < 3; d++) {
        ff[1][d] = -G1[d];
        ff[2][d] = -G2[d];
        ff[3][d] = -G3[d];
        ff[0][d] = G1[d] + G2[d] + G3[d];
      }
    }

    if (eflag) eimproper = e;

    if (newton_bond || i0 < nlocal) {
      f[i0][0] += ff[0][0];
      f[i0][1] += ff[0][1];
      f[i0][2] += ff[0][2];
    }
    if (newton_bond || i1 < nlocal) {
      f[i1][0] += ff[1][0];
      f[i1][1] += ff[1][1];
      f[i1][2] += ff[1][2];
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] += ff[2][0];
      f[i2][1] += ff[2][1];
      f[i2][2] += ff[2][2];
    }
    if (newton_bond || i3 < nlocal) {
      f[i3][0] += ff[3][0];
      f[i3][1] += ff[3][1];
      f[i3][2] += ff[3][2];
    }

    // LAMMPS virial convention: vb1 = x1 - x2, vb2 = x3 - x2, vb3 = x4 - x3
    if (evflag) {
      double t1[3];
      for (int d = 0; d < 3; d++) t1[d] = r[3][d] - r[2][d];
      ev_tally(i0, i1, i2, i3, nlocal, newton_bond, eimproper, ff[0], ff[2], ff[3], -r[1][0],
               -r[1][1], -r[1][2], r[2][0] - r[1][0], r[2][1] - r[1][1], r[2][2] - r[1][2],
               t1[0], t1[1], t1[2]);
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
