/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: shared inline geometry of the FAM force styles.

   Small vector helpers, the switching function S of the collinear and
   coplanar limits, and the reference values of FAM interactions computed
   from positions (fix fam/topology uses these to set the references of the
   interactions it creates; the styles use the same functions to capture
   unset references, so both agree bit for bit).

   Conventions (docs/architecture.md):
     angle    i j k : vertex j second; cos(theta) = r_ji.r_jk/(|r_ji||r_jk|),
                      r0_ik = |x_k - x_i|
     dihedral i j k l : A = b1 x b2, B = b2 x b3 with b1 = x_j - x_i,
                      b2 = x_k - x_j, b3 = x_l - x_k; cos(phi) = A.B/(|A||B|)
     improper c a b d : centre FIRST.  Term t has out-of-plane atom o and
                      in-plane atoms p, q:
                        t=0: o = d, plane (a, c, b)
                        t=1: o = b, plane (a, c, d)
                        t=2: o = a, plane (b, c, d)
                      with u = x_p - x_c, v = x_q - x_c, w = x_o - x_c,
                      A = u x v, sin(xi) = A.w/(|A||w|) and
                      cos(xi) = sqrt(1 - sin^2 xi) = |A x w|/(|A||w|) >= 0
                      (computed from the shared triple product, see
                      inversion_cos2).
   Switch: S(x) of x = sin^2 of a tee angle, 0 for x <= sin^2(5 deg),
   1 for x >= sin^2(10 deg), quintic smoothstep 6u^5 - 15u^4 + 10u^3 with
   u = (x - x_lo)/(x_hi - x_lo) in between.  Torsion energy carries
   S(sin^2 theta_ijk) S(sin^2 theta_jkl), inversion term t S(sin^2 theta_pcq).
   sin^2 of a tee angle is computed as |u x v|^2/(|u|^2|v|^2) (accurate near
   0 and 180 degrees); the improper computes |u x v|^2 as u^2 v^2 - (u.v)^2
   from its shared dot products (absolute error ~1e-16 in sin^2, ample for
   the switch, which is 0 below sin^2 5 deg).
------------------------------------------------------------------------- */

#ifndef LMP_FAM_GEOMETRY_H
#define LMP_FAM_GEOMETRY_H

#include <cmath>

namespace LAMMPS_NS {
namespace FAMGeom {

  // sin^2(5 deg) and sin^2(10 deg)
  static constexpr double SW_XLO = 0.007596123493895969;
  static constexpr double SW_XHI = 0.030153689607045803;

  // ---- 3-vectors ----------------------------------------------------------

  inline void sub3(const double *a, const double *b, double *c)
  {
    c[0] = a[0] - b[0];
    c[1] = a[1] - b[1];
    c[2] = a[2] - b[2];
  }
  inline double dot3(const double *a, const double *b)
  {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }
  inline void cross3(const double *a, const double *b, double *c)
  {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
  }
  inline double lensq3(const double *a) { return a[0] * a[0] + a[1] * a[1] + a[2] * a[2]; }

  // ---- switching function ---------------------------------------------------

  // S(x) and dS/dx for x = sin^2 of a tee angle
  inline double switch_S(double x, double &dSdx)
  {
    if (x >= SW_XHI) {
      dSdx = 0.0;
      return 1.0;
    }
    if (x <= SW_XLO) {
      dSdx = 0.0;
      return 0.0;
    }
    const double w = 1.0 / (SW_XHI - SW_XLO);
    const double u = (x - SW_XLO) * w;
    const double u2 = u * u;
    dSdx = 30.0 * u2 * (u2 - 2.0 * u + 1.0) * w;
    return u2 * u * (u * (6.0 * u - 15.0) + 10.0);
  }

  // switch of the tee angle between bonds u and v from Asq = |u x v|^2, usq = |u|^2 and
  // vsq = |v|^2 (one code for the styles and the reference values, so both agree bit for bit).
  // tee_full: the angle is inside [10, 170] deg, S = 1 and dS/dx = 0 exactly (fast path, no
  // division).  tee_switch, for the other tees: inv = 1/(usq vsq), x = Asq inv = sin^2 of the
  // angle; returns S(x) and dSdx = dS/dx.
  inline bool tee_full(double Asq, double usq, double vsq) { return Asq >= SW_XHI * usq * vsq; }

  inline double tee_switch(double Asq, double usq, double vsq, double &inv, double &x,
                           double &dSdx)
  {
    inv = 1.0 / (usq * vsq);
    x = Asq * inv;
    return switch_S(x, dSdx);
  }

  // sin^2 of the angle between u and v (0 if either has zero length)
  inline double sin2_between(const double *u, const double *v)
  {
    double a[3];
    cross3(u, v, a);
    const double den = lensq3(u) * lensq3(v);
    return den > 0.0 ? lensq3(a) / den : 0.0;
  }

  // ---- reference values from positions ---------------------------------------
  // All return false (values untouched) when atoms coincide.

  // angle x1 x2(vertex) x3: cos(theta) and the Urey-Bradley distance r_13
  inline bool angle_reference(const double *x1, const double *x2, const double *x3,
                              double &costheta, double &r13)
  {
    // same floating-point expressions as AngleFAM::compute()
    double d1[3], d2[3], d13[3];
    sub3(x1, x2, d1);
    sub3(x3, x2, d2);
    sub3(d2, d1, d13);
    const double r1sq = lensq3(d1), r2sq = lensq3(d2);
    if (r1sq == 0.0 || r2sq == 0.0) return false;
    costheta = dot3(d1, d2) * (1.0 / (std::sqrt(r1sq) * std::sqrt(r2sq)));
    r13 = std::sqrt(lensq3(d13));
    return true;
  }

  // dihedral x1-x2-x3-x4: cos(phi) and the switch S(sin^2 th_123) S(sin^2 th_234).
  // Returns true only when the torsion is defined (switch > 0); cosphi is then set.
  inline bool dihedral_reference(const double *x1, const double *x2, const double *x3,
                                 const double *x4, double &cosphi, double &sw)
  {
    double b1[3], b2[3], b3[3], A[3], B[3];
    sub3(x2, x1, b1);
    sub3(x3, x2, b2);
    sub3(x4, x3, b3);
    cross3(b1, b2, A);
    cross3(b2, b3, B);
    const double b1sq = lensq3(b1), b2sq = lensq3(b2), b3sq = lensq3(b3);
    sw = 0.0;
    if (b1sq == 0.0 || b2sq == 0.0 || b3sq == 0.0) return false;
    const double Asq = lensq3(A), Bsq = lensq3(B);
    // same floating-point expressions as DihedralFAM::compute()
    if (tee_full(Asq, b1sq, b2sq) && tee_full(Bsq, b2sq, b3sq)) {
      sw = 1.0;
    } else {
      double inv, x, dS;
      const double S1 = tee_switch(Asq, b1sq, b2sq, inv, x, dS);
      sw = S1 * tee_switch(Bsq, b2sq, b3sq, inv, x, dS);
    }
    if (sw <= 0.0 || !(Asq * Bsq > 0.0)) return false;
    cosphi = dot3(A, B) * (1.0 / std::sqrt(Asq * Bsq));
    return true;
  }

  // cos^2 xi of one inversion term from the triple product T (T2 = T^2, T = A.w up to sign,
  // the same T = r_a.(r_b x r_d) for the three terms of an improper), Asq = |A|^2 and
  // wsq = |w|^2: 1 - T^2/(|A|^2 |w|^2).  That form loses relative accuracy as cos xi -> 0,
  // so below cos^2 xi = INV_COS2_DIRECT it is recomputed as |A x w|^2/(|A|^2 |w|^2).
  // iAw = 1/(|A|^2 |w|^2).  One code for improper_style fam
  // and the reference values, so both agree bit for bit.
  static constexpr double INV_COS2_DIRECT = 1.0e-2;

  inline double inversion_cos2(double T2, double Asq, double wsq, const double *A, const double *w,
                               double &iAw)
  {
    iAw = 1.0 / (Asq * wsq);
    double c2 = 1.0 - T2 * iAw;
    if (c2 < INV_COS2_DIRECT) {
      double P[3];
      cross3(A, w, P);
      c2 = lensq3(P) * iAw;
    }
    return c2;
  }

  // the in-plane/out-of-plane atoms of improper term t, as positions in (c a b d) = 0..3
  // returns {p, q, o}
  inline void improper_term_atoms(int t, int &p, int &q, int &o)
  {
    static constexpr int TERM[3][3] = {{1, 2, 3}, {1, 3, 2}, {2, 3, 1}};
    p = TERM[t][0];
    q = TERM[t][1];
    o = TERM[t][2];
  }

  // improper c a b d: cos(xi0) of the three terms (docs order); defined[t] = switch > 0.
  // Undefined terms leave cosxi[t] untouched.  Returns the number of defined terms.
  // Same floating-point expressions as ImproperFAM::compute(): r_j = x_j - x_c (j = a, b, d
  // = 1, 2, 3), plane normals A0 = r1 x r2, A1 = r1 x r3, A2 = r2 x r3, T = r1.A2,
  // |A_t|^2 = r_p^2 r_q^2 - (r_p.r_q)^2.
  inline int improper_reference(const double *xc, const double *xa, const double *xb,
                                const double *xd, double *cosxi, bool *defined)
  {
    double r[4][3], dsq[4], A[3][3], dd[3];
    sub3(xa, xc, r[1]);
    sub3(xb, xc, r[2]);
    sub3(xd, xc, r[3]);
    dsq[1] = lensq3(r[1]);
    dsq[2] = lensq3(r[2]);
    dsq[3] = lensq3(r[3]);
    defined[0] = defined[1] = defined[2] = false;
    if (dsq[1] == 0.0 || dsq[2] == 0.0 || dsq[3] == 0.0) return 0;
    cross3(r[1], r[2], A[0]);
    cross3(r[1], r[3], A[1]);
    cross3(r[2], r[3], A[2]);
    const double T = dot3(r[1], A[2]);
    const double T2 = T * T;
    dd[0] = dot3(r[1], r[2]);
    dd[1] = dot3(r[1], r[3]);
    dd[2] = dot3(r[2], r[3]);
    int n = 0;
    for (int t = 0; t < 3; t++) {
      int p, q, o;
      improper_term_atoms(t, p, q, o);
      const double Asq = dsq[p] * dsq[q] - dd[t] * dd[t];
      double sw;
      if (tee_full(Asq, dsq[p], dsq[q])) {
        sw = 1.0;
      } else {
        double inv, x, dS;
        sw = tee_switch(Asq, dsq[p], dsq[q], inv, x, dS);
      }
      if (sw <= 0.0 || !(Asq * dsq[o] > 0.0)) continue;
      double iAw;
      cosxi[t] = std::sqrt(inversion_cos2(T2, Asq, dsq[o], A[t], r[o], iAw));
      defined[t] = true;
      n++;
    }
    return n;
  }

}    // namespace FAMGeom
}    // namespace LAMMPS_NS

#endif
