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
using namespace FAMGeom;

/* ---------------------------------------------------------------------- */

ImproperFAM::ImproperFAM(LAMMPS *lmp) : Improper(lmp), k_p(nullptr), fixref(nullptr), every(1)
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

/* ----------------------------------------------------------------------
   one inversion term t (compile-time p, q, o so that the shared arrays stay in
   registers); adds its energy to e and its gradient coefficients to a, b, g
   (T form) or, for cos^2 xi < INV_COS2_DIRECT, its direct gradient to ff
------------------------------------------------------------------------- */

namespace {

struct ImpShared {
  double r[4][3], dsq[4], A[3][3], dd[3], T, T2;    // dd[t] = r_p.r_q of term t
  // gradient coefficients in units of -kp/2 (a: of T, b[t]: of |A_t|^2, g[j]: of r_j^2) and
  // e = sum_t S_t (cos xi_t - cos xi0_t)^2
  double a, b[3], g[4], e;
  bool any, direct, newref;
};

template <int t, int p, int q, int o, bool FULL>
inline __attribute__((always_inline)) void improper_term_body(ImpShared &s, double (&ff)[4][3],
                                                              double (&c0v)[3], double kp,
                                                              const double *ref, double Asq)
{
  const double usq = s.dsq[p], vsq = s.dsq[q], wsq = s.dsq[o];
  double S = 1.0, dS = 0.0, xs = 0.0, iuv = 0.0;
  if (!FULL) {
    S = tee_switch(Asq, usq, vsq, iuv, xs, dS);
    if (S <= 0.0) return;    // (near-)collinear in-plane tee: term switched off
  }
  if (!(Asq * wsq > 0.0)) return;    // coincident atoms, or under/overflow: switched off
  s.any = true;

  const double *At = s.A[t], *w = s.r[o];
  // cos^2 xi: the expressions of FAMGeom::inversion_cos2
  const double iAw = 1.0 / (Asq * wsq);
  double c2 = 1.0 - s.T2 * iAw;
  const bool tform = c2 >= INV_COS2_DIRECT;
  if (!tform) {
    double P[3];
    cross3(At, w, P);
    c2 = lensq3(P) * iAw;
  }
  const double cx = sqrt(c2);
  double c0 = ref[t];
  if (c0 == FAM_UNSET) {
    if (!s.newref) {    // c0v: the references incl. the captured ones
      c0v[0] = ref[0];
      c0v[1] = ref[1];
      c0v[2] = ref[2];
      s.newref = true;
    }
    c0v[t] = c0 = cx;
  }

  const double dc = cx - c0;
  const double sdc = FULL ? dc : S * dc;
  s.e += sdc * dc;

  if (tform) {
    // dE = hc [2 T iAw dT - sin^2 xi (d|A|^2/|A|^2 + dw^2/w^2)], hc = -kp S dc/(2 cx)
    const double k = sdc * iAw / cx;
    const double m = k * s.T2 * iAw;
    s.a += k * s.T;
    s.b[t] -= m * wsq;
    s.g[o] -= m * Asq;
  } else if (c2 > 0.0) {
    // direct: d cx/dA = (w x P)/(cx |A|^2 |w|^2) - cx A/|A|^2, d cx/dw = (P x A)/(...) - cx w/|w|^2
    if (!s.direct) {
      s.direct = true;
      for (int j = 0; j < 4; j++) ff[j][0] = ff[j][1] = ff[j][2] = 0.0;
    }
    const double *u = s.r[p], *v = s.r[q];
    const double pref = kp * sdc;
    const double piPAw = pref * iAw / cx;
    double P[3], wP[3], PA[3], gA[3], gw[3], Gu[3], Gv[3];
    cross3(At, w, P);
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

  if (!FULL) {
    // switch: d(S V) = V dS [iuv d|A|^2 - x (du^2/u^2 + dv^2/v^2)], V = kp dc^2/2
    const double es = -dc * dc * dS;    // V dS in units of -kp/2
    s.b[t] += es * iuv;
    s.g[p] -= es * xs / usq;
    s.g[q] -= es * xs / vsq;
  }
}

// one inversion term t: in-plane p, q, out-of-plane o (compile-time, so that the shared
// arrays stay in registers); fast path when the in-plane tee is inside [10, 170] deg
template <int t, int p, int q, int o>
inline __attribute__((always_inline)) void improper_term(ImpShared &s, double (&ff)[4][3],
                                                         double (&c0v)[3], double kp,
                                                         const double *ref)
{
  // |A_t|^2 = r_p^2 r_q^2 - (r_p.r_q)^2 (the expression of FAMGeom::improper_reference)
  const double Asq = s.dsq[p] * s.dsq[q] - s.dd[t] * s.dd[t];
  if (tee_full(Asq, s.dsq[p], s.dsq[q]))
    improper_term_body<t, p, q, o, true>(s, ff, c0v, kp, ref, Asq);
  else
    improper_term_body<t, p, q, o, false>(s, ff, c0v, kp, ref, Asq);
}
}    // namespace

/* ---------------------------------------------------------------------- */

// the interaction loop; SCALED: multiply the forces by w (every K, fam_every.h)
template <bool SCALED> void ImproperFAM::eval(int eflag, double w)
{
  // Shared-quantity kernel.  With r_j = x_j - x_c (j = 1, 2, 3 for a, b, d), the three
  // planes have normals A0 = r1 x r2 (t=0), A1 = r1 x r3 (t=1), A2 = r2 x r3 (t=2), and
  // A_t.w_t = +-T with T = r1.(r2 x r3) for every t.  With q_t = sin^2 xi_t = T^2/(|A_t|^2 w_t^2)
  // and cos xi_t = sqrt(1 - q_t),
  //   d cos xi_t = -1/(2 cos xi_t) [2 T dT/(|A_t|^2 w_t^2) - q_t (d|A_t|^2/|A_t|^2 + dw_t^2/w_t^2)]
  // so the gradient of the whole improper is  dE/dr_i = a (dT/dr_i) + sum_j M_ij r_j
  // (dT/dr1 = A2, dT/dr2 = -A1, dT/dr3 = A0; |A_pq|^2 = r_p^2 r_q^2 - (r_p.r_q)^2), one scalar
  // a and a symmetric 3x3 M collected from the three terms.  cos^2 xi = 1 - q_t comes from
  // FAMGeom::inversion_cos2 (also used by FAMGeom::improper_reference: bit-identical captured
  // references), which switches to |A x w|^2/(|A|^2 w^2) below INV_COS2_DIRECT; there the
  // T form of the gradient would also lose digits (it divides an O(cos xi) difference by
  // cos xi), so such a term uses the direct gradient through P = A x w (zero subgradient at
  // P = 0).
  int i0, i1, i2, i3, type;
  ImpShared s;
  double(&r)[4][3] = s.r;
  double(&dsq)[4] = s.dsq;
  double(&A)[3][3] = s.A;
  double ff[4][3], c0v[3];
  double eimproper;

  eimproper = 0.0;

  fixref->ensure_list(FAMKinds::IMPROPER);
  const double *lvals = fixref->list_vals(FAMKinds::IMPROPER);

  double **x = atom->x;
  double **f = atom->f;
  tagint *tag = atom->tag;
  int **improperlist = neighbor->improperlist;
  int nimproperlist = neighbor->nimproperlist;
  int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;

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

    cross3(r[1], r[2], A[0]);
    cross3(r[1], r[3], A[1]);
    cross3(r[2], r[3], A[2]);
    s.T = dot3(r[1], A[2]);
    s.T2 = s.T * s.T;
    const double d12 = s.dd[0] = dot3(r[1], r[2]);
    const double d13 = s.dd[1] = dot3(r[1], r[3]);
    const double d23 = s.dd[2] = dot3(r[2], r[3]);

    const double *ref = lvals + (bigint) n * FixFAMReference::NVAL[FAMKinds::IMPROPER];
    s.newref = s.any = s.direct = false;
    s.e = s.a = 0.0;
    s.b[0] = s.b[1] = s.b[2] = 0.0;
    s.g[1] = s.g[2] = s.g[3] = 0.0;

    // term t: in-plane p, q, out-of-plane o (positions in c a b d)
    improper_term<0, 1, 2, 3>(s, ff, c0v, kp, ref);
    improper_term<1, 1, 3, 2>(s, ff, c0v, kp, ref);
    improper_term<2, 2, 3, 1>(s, ff, c0v, kp, ref);

    if (s.newref) fixref->capture(FAMKinds::IMPROPER, n, c0v);
    if (!s.any) {
      // every term contains all three bonds: a bond of length 0 switches all of them off
      if (dsq[1] == 0.0 || dsq[2] == 0.0 || dsq[3] == 0.0)
        error->one(FLERR,
                   "Improper_style fam: coincident atoms in improper {} {} {} {} at step {}",
                   tag[i0], tag[i1], tag[i2], tag[i3], update->ntimestep);
      continue;
    }
    const double *b = s.b, *g = s.g;
    const double a = -kp * s.a;    // the coefficients were collected in units of -kp/2

    // assemble: d|A_pq|^2/dr_p = 2 r_q^2 r_p - 2 (r_p.r_q) r_q ; dr_j^2/dr_j = 2 r_j
    const double M11 = -kp * (g[1] + b[0] * dsq[2] + b[1] * dsq[3]);
    const double M22 = -kp * (g[2] + b[0] * dsq[1] + b[2] * dsq[3]);
    const double M33 = -kp * (g[3] + b[1] * dsq[1] + b[2] * dsq[2]);
    const double M12 = kp * b[0] * d12, M13 = kp * b[1] * d13, M23 = kp * b[2] * d23;
    double G1[3], G2[3], G3[3];
#define FAM_IMP_G(d)                                                               \
  G1[d] = a * A[2][d] + M11 * r[1][d] + M12 * r[2][d] + M13 * r[3][d];             \
  G2[d] = M12 * r[1][d] + M22 * r[2][d] + M23 * r[3][d] - a * A[1][d];             \
  G3[d] = a * A[0][d] + M13 * r[1][d] + M23 * r[2][d] + M33 * r[3][d];
    FAM_IMP_G(0)
    FAM_IMP_G(1)
    FAM_IMP_G(2)
#undef FAM_IMP_G
    if (s.direct)    // ff holds minus the direct gradients of terms near the cusp
      for (int d = 0; d < 3; d++) {
        G1[d] -= ff[1][d];
        G2[d] -= ff[2][d];
        G3[d] -= ff[3][d];
      }
    if (SCALED)
      for (int d = 0; d < 3; d++) {
        G1[d] *= w;
        G2[d] *= w;
        G3[d] *= w;
      }
    // forces: F_j = -G_j (j = a, b, d), F_c = G1 + G2 + G3
    if (newton_bond || i0 < nlocal) {
      f[i0][0] += G1[0] + G2[0] + G3[0];
      f[i0][1] += G1[1] + G2[1] + G3[1];
      f[i0][2] += G1[2] + G2[2] + G3[2];
    }
    if (newton_bond || i1 < nlocal) {
      f[i1][0] -= G1[0];
      f[i1][1] -= G1[1];
      f[i1][2] -= G1[2];
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] -= G2[0];
      f[i2][1] -= G2[1];
      f[i2][2] -= G2[2];
    }
    if (newton_bond || i3 < nlocal) {
      f[i3][0] -= G3[0];
      f[i3][1] -= G3[1];
      f[i3][2] -= G3[2];
    }

    // LAMMPS virial convention: vb1 = x1 - x2, vb2 = x3 - x2, vb3 = x4 - x3
    if (evflag) {
      double t1[3];
      for (int d = 0; d < 3; d++) {
        t1[d] = r[3][d] - r[2][d];
        ff[0][d] = G1[d] + G2[d] + G3[d];
        ff[2][d] = -G2[d];
        ff[3][d] = -G3[d];
      }
      if (eflag) eimproper = 0.5 * kp * s.e;
      ev_tally(i0, i1, i2, i3, nlocal, newton_bond, eimproper, ff[0], ff[2], ff[3], -r[1][0],
               -r[1][1], -r[1][2], r[2][0] - r[1][0], r[2][1] - r[1][1], r[2][2] - r[1][2],
               t1[0], t1[1], t1[2]);
    }
  }
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  FAMEvery::dispatch(every, update->ntimestep, evflag,
                     [&](auto scaled, double w) { eval<decltype(scaled)::value>(eflag, w); });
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
   improper_style fam [every K] (fam_every.h)
------------------------------------------------------------------------- */

void ImproperFAM::settings(int narg, char **arg)
{
  every = FAMEvery::parse(lmp, "improper_style fam", narg, arg);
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
  FAMEvery::check_integrator(lmp, "improper_style fam", every);
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  fwrite(&k_p[1], sizeof(double), atom->nimpropertypes, fp);
}

/* ---------------------------------------------------------------------- */

void ImproperFAM::read_restart(FILE *fp)
{
  allocate();
  read_restart_settings(fp);
  if (comm->me == 0)
    utils::sfread(FLERR, &k_p[1], sizeof(double), atom->nimpropertypes, fp, nullptr, error);
  MPI_Bcast(&k_p[1], atom->nimpropertypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->nimpropertypes; i++) setflag[i] = 1;
}

/* ----------------------------------------------------------------------
   the style settings (every K) in restart files
------------------------------------------------------------------------- */

void ImproperFAM::write_restart_settings(FILE *fp)
{
  FAMEvery::write_restart(fp, every);
}

void ImproperFAM::read_restart_settings(FILE *fp)
{
  FAMEvery::read_restart(lmp, fp, every);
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
