/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: bond_style fam (Flexible Aggregate Model spring, Eq. 4)
   E = 1/2 k_s (r - r0)^2; y_cr (critical breaking distance) is stored for
   fix fam/topology and never acted on here.
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(fam,BondFAM);
// clang-format on
#else

#ifndef LMP_BOND_FAM_H
#define LMP_BOND_FAM_H

#include "bond.h"

namespace LAMMPS_NS {

class BondFAM : public Bond {
 public:
  BondFAM(class LAMMPS *);
  ~BondFAM() override;
  void compute(int, int) override;
  void coeff(int, char **) override;
  void init() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  void born_matrix(int, double, int, int, double &, double &) override;
  void *extract(const char *, int &) override;

 protected:
  double *k_s, *r0, *y_cr;

  virtual void allocate();
};

}    // namespace LAMMPS_NS

#endif
#endif
