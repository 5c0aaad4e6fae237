/* ----------------------------------------------------------------------
   FAM for LAMMPS: the proof that no bond event can happen any more.  See
   fam_separation.h.
------------------------------------------------------------------------- */

#include "fam_separation.h"

#include "atom.h"
#include "bond.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

using namespace LAMMPS_NS;

namespace {
// one gathered atom: tag, partner tag (0: none), bond type stored here (0: none), mass,
// unwrapped position, velocity
constexpr int NREC = 10;
enum { TAG = 0, PARTNER, BTYPE, MASS, X, V = X + 3 };
enum { PROVEN = 0, TOPOLOGY, MOVING_OTHER, DIMER_ENERGY, MAY_MEET, MAY_REACH_WALL, TOO_MANY };

struct Fragment {
  double m, x[3], v[3], r;    // mass, centre of mass, its velocity, radius bound
};
}    // namespace

/* ---------------------------------------------------------------------- */

FAMSeparation::FAMSeparation(LAMMPS *lmp) :
    Pointers(lmp), ks(nullptr), r0(nullptr), ycr(nullptr), r0max(0.0), failure(TOPOLOGY)
{
}

/* ---------------------------------------------------------------------- */

void FAMSeparation::init(const char *who)
{
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "{} separated yes: the box must not be periodic (fragments could meet "
               "through a periodic image)", who);
  if (atom->molecular != Atom::MOLECULAR || !atom->nspecial)
    error->all(FLERR, "{} separated yes needs a molecular atom style with special lists", who);
  if (!force->bond || !utils::strmatch(force->bond_style, "^fam"))
    error->all(FLERR, "{} separated yes needs bond_style fam", who);
  int dim = 0;
  ks = static_cast<double *>(force->bond->extract("k_s", dim));
  r0 = static_cast<double *>(force->bond->extract("r0", dim));
  ycr = static_cast<double *>(force->bond->extract("y_cr", dim));
  if (!ks || !r0 || !ycr) error->all(FLERR, "{}: bond_style fam exposes no k_s/r0/y_cr", who);
  r0max = 0.0;
  for (int t = 1; t <= atom->nbondtypes; t++) r0max = std::max(r0max, r0[t]);
}

/* ---------------------------------------------------------------------- */

bool FAMSeparation::proven(int groupbit)
{
  const int nlocal = atom->nlocal;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  double **x = atom->x;
  double **v = atom->v;

  // local tests: topology (singlets and free dimers only) and a wall at rest
  int bad = 0;
  const double big = std::numeric_limits<double>::max();
  double box[6] = {big, big, big, big, big, big};    // -lo, hi of the atoms outside the group
  for (int i = 0; i < nlocal && !bad; i++) {
    if (!(mask[i] & groupbit)) {
      if (v[i][0] != 0.0 || v[i][1] != 0.0 || v[i][2] != 0.0) bad = MOVING_OTHER;
      for (int d = 0; d < 3; d++) {
        box[2 * d] = std::min(box[2 * d], x[i][d]);
        box[2 * d + 1] = std::min(box[2 * d + 1], -x[i][d]);
      }
      continue;
    }
    const int n12 = atom->nspecial[i][0];
    if (n12 > 1) bad = TOPOLOGY;
    if (n12 == 1) {
      const int j = atom->map(atom->special[i][0]);
      if (j < 0 || !(mask[j] & groupbit)) bad = TOPOLOGY;
    }
  }
  int anybad = 0;
  MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, world);
  if (anybad) {
    failure = anybad;
    return false;
  }
  double wallbox[6];
  MPI_Allreduce(box, wallbox, 6, MPI_DOUBLE, MPI_MIN, world);
  const bool haswall = wallbox[0] < big;
  for (int d = 0; d < 3; d++) wallbox[2 * d + 1] = -wallbox[2 * d + 1];    // lo, hi per axis

  // gather the group's atoms
  mine.clear();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double rec[NREC] = {0.0};
    rec[TAG] = static_cast<double>(tag[i]);
    if (atom->nspecial[i][0] == 1) {
      const tagint p = atom->special[i][0];
      rec[PARTNER] = static_cast<double>(p);
      for (int m = 0; m < atom->num_bond[i]; m++)
        if (atom->bond_atom[i][m] == p) rec[BTYPE] = atom->bond_type[i][m];
    }
    rec[MASS] = atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
    domain->unmap(x[i], atom->image[i], &rec[X]);
    for (int d = 0; d < 3; d++) rec[V + d] = v[i][d];
    mine.insert(mine.end(), rec, rec + NREC);
  }
  const int nmine = static_cast<int>(mine.size());
  counts.resize(comm->nprocs);
  displs.resize(comm->nprocs);
  MPI_Allgather(&nmine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < comm->nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  all.resize(total);
  MPI_Gatherv(mine.data(), nmine, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
              MPI_DOUBLE, 0, world);

  // rank 0 decides
  int result = PROVEN;
  if (comm->me == 0) {
    const int n = total / NREC;
    std::unordered_map<tagint, int> index;
    for (int a = 0; a < n; a++) index[static_cast<tagint>(all[a * NREC + TAG])] = a;
    std::vector<Fragment> frags;
    const double dt = update->dt;
    for (int a = 0; a < n && result == PROVEN; a++) {
      const double *ra = &all[a * NREC];
      const tagint ta = static_cast<tagint>(ra[TAG]), pa = static_cast<tagint>(ra[PARTNER]);
      if (pa == 0) {
        frags.push_back({ra[MASS], {ra[X], ra[X + 1], ra[X + 2]}, {ra[V], ra[V + 1], ra[V + 2]},
                         0.0});
        continue;
      }
      if (pa < ta) continue;    // the dimer is made at its smaller tag
      auto it = index.find(pa);
      if (it == index.end()) {
        result = TOPOLOGY;
        break;
      }
      const double *rb = &all[it->second * NREC];
      const int bt = static_cast<int>(std::max(ra[BTYPE], rb[BTYPE]));
      if (static_cast<tagint>(rb[PARTNER]) != ta || bt < 1 || bt > atom->nbondtypes) {
        result = TOPOLOGY;
        break;
      }
      const double ma = ra[MASS], mb = rb[MASS], m = ma + mb, mu = ma * mb / m;
      double dx[3], dv[3], r2 = 0.0, v2 = 0.0;
      for (int d = 0; d < 3; d++) {
        dx[d] = ra[X + d] - rb[X + d];
        dv[d] = ra[V + d] - rb[V + d];
        r2 += dx[d] * dx[d];
        v2 += dv[d] * dv[d];
      }
      const double r = sqrt(r2);
      const double eint = 0.5 * mu * v2 + 0.5 * ks[bt] * (r - r0[bt]) * (r - r0[bt]);
      const double ebreak = 0.5 * ks[bt] * (ycr[bt] - r0[bt]) * (ycr[bt] - r0[bt]);
      const double wdt = sqrt(ks[bt] / mu) * dt;
      const double verlet = 1.0 - 0.25 * wdt * wdt;
      if (!(r < ycr[bt]) || verlet <= 0.0 || !(eint <= ENERGY_SHARE * verlet * ebreak)) {
        result = DIMER_ENERGY;
        break;
      }
      Fragment f;
      f.m = m;
      for (int d = 0; d < 3; d++) {
        f.x[d] = (ma * ra[X + d] + mb * rb[X + d]) / m;
        f.v[d] = (ma * ra[V + d] + mb * rb[V + d]) / m;
      }
      f.r = ycr[bt] * std::max(ma, mb) / m;
      frags.push_back(f);
    }
    const int nf = static_cast<int>(frags.size());
    if (result == PROVEN && nf > MAX_FRAGMENTS) result = TOO_MANY;
    // the wall: the line of a fragment's centre (t >= 0) misses the box of the atoms
    // outside the group grown by the fragment's radius and any contact distance
    for (int a = 0; a < nf && result == PROVEN && haswall; a++) {
      const Fragment &f = frags[a];
      const double grow = f.r + r0max;
      double t0 = 0.0, t1 = big;
      for (int d = 0; d < 3 && t0 <= t1; d++) {
        const double lo = wallbox[2 * d] - grow, hi = wallbox[2 * d + 1] + grow;
        if (f.v[d] == 0.0) {
          if (f.x[d] < lo || f.x[d] > hi) t1 = -1.0;    // never inside this slab
          continue;
        }
        double ta = (lo - f.x[d]) / f.v[d], tb = (hi - f.x[d]) / f.v[d];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 <= t1) result = MAY_REACH_WALL;
    }
    // every pair: the closest approach of the centres (t >= 0) beyond both radii and any
    // contact distance
    for (int a = 0; a < nf && result == PROVEN; a++)
      for (int b = a + 1; b < nf; b++) {
        double d2 = 0.0, dot = 0.0, w2 = 0.0;
        for (int d = 0; d < 3; d++) {
          const double dx = frags[b].x[d] - frags[a].x[d];
          const double dv = frags[b].v[d] - frags[a].v[d];
          d2 += dx * dx;
          dot += dx * dv;
          w2 += dv * dv;
        }
        const double closest2 = (dot >= 0.0 || w2 == 0.0) ? d2 : d2 - dot * dot / w2;
        const double reach = frags[a].r + frags[b].r + r0max;
        if (!(closest2 > reach * reach) || !(d2 > reach * reach)) {
          result = MAY_MEET;
          break;
        }
      }
  }
  MPI_Bcast(&result, 1, MPI_INT, 0, world);
  failure = result;
  return result == PROVEN;
}
