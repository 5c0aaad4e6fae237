/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: the block Gershgorin bound of the highest angular
   frequency of the current bond network, used by fix fam/timestep (to set
   the step) and by fix fam/topology (to refuse an unstable one).

     omega_b^2 = max_i [ sum_j k_ij / m_i + sum_{j moving} k_ij / sqrt(m_i m_j) ]

   over the moving atoms i, j over the bond partners of i (the FAM springs:
   k_s of their bond type times max(1, |1 - r0/r|), the norm of the Hessian
   of 1/2 k (r - r0)^2) and the outer atoms of i's tees (the Urey-Bradley
   springs k_ub of angle_style fam).  Partners that do not move (the wall)
   enter only the diagonal.  omega_b is at least the highest angular
   frequency of the mass-weighted spring Hessian (tests/test_timestep.py);
   velocity Verlet is stable for omega dt < VERLET_LIMIT = 2.

   Owns: the per-atom row sums (owned + ghost), the per-type constants read
   from the styles.  Mirrors: the bond/angle neighbor lists (fam_kinds.h),
   Bond/Angle::extract("k_s", "r0", "k_ub") of the FAM styles, and
   Comm::reverse_comm(Fix *) through the calling fix (newton_bond on: ghost
   rows are summed into their owners).  Collective.
------------------------------------------------------------------------- */

#ifndef LMP_FAM_STEP_BOUND_H
#define LMP_FAM_STEP_BOUND_H

#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {

class FAMStepBound : protected Pointers {
 public:
  static constexpr double VERLET_LIMIT = 2.0;    // velocity Verlet: stable for omega dt < 2

  FAMStepBound(class LAMMPS *);
  ~FAMStepBound() override;
  // read k_s, r0 (bond_style fam) and k_ub (angle_style fam); who names the caller.  Another
  // angle style is an error, or with lenient its springs are left out
  void init(const char *who, bool lenient = false);
  // omega_b over the atoms in group bit groupbit that are not of a wall type (iswall[itype];
  // nullptr: no wall types).  commfix: the fix whose pack/unpack_reverse_comm call
  // pack_reverse/unpack_reverse below (comm_reverse >= 1).  only: if given, the rows of
  // these local atoms only (sorted or not, no duplicates needed): the springs that touch
  // one of them or a ghost atom are summed, so the work is one filtered pass over the bond
  // and angle lists; verify: compare those rows with the full pass (error if different).
  // Collective.
  double omega(int groupbit, const int *iswall, class Fix *commfix,
               const std::vector<int> *only = nullptr, bool verify = false);
  int pack_reverse(int n, int first, double *buf);
  void unpack_reverse(int n, int *list, double *buf);
  double memory_usage() const;

 private:
  double *ks, *r0, *kub;    // per bond / angle type (from bond_style / angle_style fam)
  int nmax;
  double *row;              // per-atom Gershgorin row sum (owned + ghost)
  std::vector<char> mark;   // omega(only): 1 for the local atoms of only
  void sum_rows(int groupbit, const int *iswall, class Fix *commfix,
                const std::vector<int> *only);
};

}    // namespace LAMMPS_NS

#endif
