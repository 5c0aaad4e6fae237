/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: the proof that no bond event can happen any more, used by
   fix fam/settle (keyword "separated yes") to end an impact whose fragments
   fly apart.

   It holds when all of these hold (tested in this order; the first failure
   ends the test):
   - no atom of the group has more than one bond partner and none is bonded
     to an atom outside the group (no wall bonds): the group is singlets and
     free dimers, which have no internal configurations (no tee, torsion or
     inversion), so nothing but a bond break inside a dimer or a contact
     between two fragments or with the wall can change the topology;
   - every atom outside the group is at rest (the wall never moves);
   - every dimer keeps its bond: its internal energy 1/2 mu |v1 - v2|^2 +
     1/2 k_s (r - r0)^2 (reduced mass mu; rotation included) is at most
     1/2 of the energy 1/2 k_s (y_cr - r0)^2 at which the bond breaks,
     times 1 - (omega dt / 2)^2 (omega^2 = k_s / mu: the largest excess of
     velocity Verlet's stretch over the energy's), and fam/damping only
     dissipates, so the bond can never reach y_cr;
   - the fragments never meet: every atom of a fragment stays within R of
     its centre of mass (0 for a singlet, y_cr m_max / (m1 + m2) for a
     dimer), the centres move on straight lines at constant velocity (no
     force acts between fragments, damping is internal), and for every pair
     the closest approach of the two lines (now or later) is farther than
     R_a + R_b + r0_max (the largest contact distance of any bond type);
   - no fragment reaches the wall: the line of its centre (now or later)
     misses the bounding box of the atoms outside the group grown by R +
     r0_max.
   Positions are unwrapped (the box must not be periodic: checked in
   init()).  Atoms are gathered to every rank and rank 0 decides (the same
   answer on any number of ranks).  Collective.

   Mirrors: atom->nspecial/special (1-2 partners, kept current by fix
   fam/topology), Bond::extract("k_s", "r0", "y_cr") of bond_style fam.
------------------------------------------------------------------------- */

#ifndef LMP_FAM_SEPARATION_H
#define LMP_FAM_SEPARATION_H

#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {

class FAMSeparation : protected Pointers {
 public:
  FAMSeparation(class LAMMPS *);
  // read k_s, r0, y_cr of bond_style fam; who names the caller in errors
  void init(const char *who);
  // true if no bond event can happen any more (see above); groupbit: the moving atoms
  bool proven(int groupbit);
  // why the last test failed (for diagnostics): 0 proven, 1 topology, 2 moving non-group
  // atom, 3 dimer energy, 4 fragments may meet, 5 may reach the wall, 6 too many fragments
  int last_failure() const { return failure; }

  static constexpr double ENERGY_SHARE = 0.5;    // of the break energy, see above
  static constexpr int MAX_FRAGMENTS = 4000;     // above: not tested (pairs are O(F^2))

 private:
  double *ks, *r0, *ycr;
  double r0max;
  int failure;
  std::vector<double> mine, all;
  std::vector<int> counts, displs;
};

}    // namespace LAMMPS_NS

#endif
