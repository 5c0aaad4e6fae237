/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: fix fam/settle, the end criterion of an impact.

   Stops a run (the way "fix halt ... error continue" does: the run loop
   ends after the current step, later runs are not affected) once the
   group has settled: at the end of a window of simulated time in which
     (a) fix fam/topology's global event counter did not change,
     (b) fix fam/damping dissipated at most etol * 1/2 M U^2, and
     (c) no atom of the group (inside the approach region) moves toward
         the wall (-z) faster than vrest * U,
   with U = max(speed, ufloor) and M the group's mass ("approach none":
   no test (c), vrest optional, for free fragments without a wall, as in
   inputs/collision.in); with "separated yes" also at any check at which
   fam_separation.h proves that no bond event can happen any more (the
   group is singlets and free dimers flying apart and away from the wall);
   or once the time after contact reaches tmax.  The test runs every "check" time (rounded
   to whole steps of the current dt); a window restarts at the first check
   after a topology change and after every failed test.  Every decision
   uses global quantities only, so all ranks stop on the same step.
   Guards: an atom of the group that first goes below the wall plane
   inside the "wall" region (it passed through the wall; one that goes
   around the wall's edge is not), a lost atom or a non-finite
   position/velocity stops with an error at the next check.
   See docs/styles/fix_fam_settle.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(fam/settle,FixFAMSettle);
// clang-format on
#else

#ifndef LMP_FIX_FAM_SETTLE_H
#define LMP_FIX_FAM_SETTLE_H

#include "fix.h"

#include <map>
#include <string>
#include <utility>

namespace LAMMPS_NS {

class FixFAMSettle : public Fix {
 public:
  FixFAMSettle(class LAMMPS *, int, char **);
  ~FixFAMSettle() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_vector(int) override;

  enum Reason { RUNNING = 0, SETTLED = 1, TMAX = 2, SEPARATED = 3 };

 private:
  std::string topo_id, damp_id, approach_id, wall_id;
  Fix *topo, *damp;
  class Region *approach, *wall;

  // settings (time in LAMMPS time units)
  double speed, ufloor, check_time, window, vrest, etol, tmin, tmax, contact;
  double wall_z;             // the wall plane (keyword wall)
  int separated;             // keyword separated: end when fam_separation.h proves it
  class FAMSeparation *separation;

  // derived at the first set-up
  int started;
  double tstart;             // simulated time at the first set-up
  double mass;               // total mass of the group
  bigint natoms0;            // atoms in the group at the first set-up
  double uend, vmax, emax, ke;

  // window bookkeeping (steps and times since tstart)
  bigint next_check;
  bigint events_seen;        // event count at the last step
  int changed;               // an event since the last check
  double t_change;           // time of the last topology change
  double t_window, d_window; // start of the window: time and dissipated energy
  double d_last;             // dissipation of the last closed window
  double v_last;             // largest approach speed at the last check
  double t_stop;             // time at which this fix stopped the run
  bigint nchecks;
  int reason;
  int forced;                // this fix forced the timer's timeout (reset in post_run)
  // first step below the wall plane per atom: inside the wall region (1) or not (0)
  std::map<tagint, std::pair<bigint, int>> pending;    // this rank, since the last test
  std::map<tagint, int> crossed;                       // all ranks, classified at tests

  double now() const;
  bigint event_count() const;
  bigint check_interval() const;
  double approach_speed_and_guards();
  void note_crossings();
  void classify_crossings();
  void stop(int);
};

}    // namespace LAMMPS_NS

#endif
#endif
