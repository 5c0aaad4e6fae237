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
                      cos(xi) = sqrt(1 - sin^2 xi) = |A x w|/(|A||w|) >= 0.
   Switch: S(x) of x = sin^2 of a tee angle, 0 for x <= sin^2(5 deg),
   1 for x >= sin^2(10 deg), quintic smoothstep 6u^5 - 15u^4 + 10u^3 with
   u = (x - x_lo)/(x_hi - x_lo) in between.  Torsion energy carries
   S(sin^2 theta_ijk) S(sin^2 theta_jkl), inversion term t S(sin^2 theta_pcq).
   sin^2 of a tee angle is computed as |u x v|^2/(|u|^2|v|^2) (accurate near
   0 and 180 degrees).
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

  // one inversion term: centre xc, in-plane xp, xq, out-of-plane xo.
  // Returns true when the term is defined (switch S(sin^2 th_pcq) > 0); cosxi set.
  inline bool inversion_term_reference(const double *xc, const double *xp, const double *xq,
                                       const double *xo, double &cosxi, double &sw)
  {
    double u[3], v[3], w[3], A[3], P[3];
    sub3(xp, xc, u);
    sub3(xq, xc, v);
    sub3(xo, xc, w);
    const double usq = lensq3(u), vsq = lensq3(v), wsq = lensq3(w);
    sw = 0.0;
    if (usq == 0.0 || vsq == 0.0 || wsq == 0.0) return false;
    cross3(u, v, A);
    const double Asq = lensq3(A);
    // same floating-point expressions as ImproperFAM::compute()
    if (tee_full(Asq, usq, vsq)) {
      sw = 1.0;
    } else {
      double inv, x, dS;
      sw = tee_switch(Asq, usq, vsq, inv, x, dS);
    }
    if (sw <= 0.0 || !(Asq * wsq > 0.0)) return false;
    cross3(A, w, P);
    cosxi = std::sqrt(lensq3(P) * (1.0 / (Asq * wsq)));
    return true;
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
  inline int improper_reference(const double *xc, const double *xa, const double *xb,
                                const double *xd, double *cosxi, bool *defined)
  {
    const double *xx[4] = {xc, xa, xb, xd};
    int n = 0;
    for (int t = 0; t < 3; t++) {
      int p, q, o;
      double sw;
      improper_term_atoms(t, p, q, o);
      defined[t] = inversion_term_reference(xc, xx[p], xx[q], xx[o], cosxi[t], sw);
      if (defined[t]) n++;
    }
    return n;
  }

}    // namespace FAMGeom
}    // namespace LAMMPS_NS

#endif
