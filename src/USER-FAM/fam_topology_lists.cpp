/* ----------------------------------------------------------------------
   FAM for LAMMPS: topology neighbor lists patched after bond events.
   What it owns and which LAMMPS internals it mirrors: fam_topology_lists.h.
------------------------------------------------------------------------- */

#include "fam_topology_lists.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "fix_fam_reference.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FAMKinds;

/* ---------------------------------------------------------------------- */

FAMTopologyLists::FAMTopologyLists(LAMMPS *lmp) : Pointers(lmp)
{
  for (int k = 0; k < NKIND; k++)
    for (int b = 0; b < 2; b++) {
      tlist[k][b] = nullptr;
      tcap[k][b] = 0;
    }
}

FAMTopologyLists::~FAMTopologyLists()
{
  for (int k = 0; k < NKIND; k++)
    for (int b = 0; b < 2; b++) memory->destroy(tlist[k][b]);
}

/* ----------------------------------------------------------------------
   Only the blocks of touched atoms can change (no atom moved to another
   index: no neighbor build), so they are re-emitted as NTopo*::build()
   emits them and every other entry is copied: the same lists, in the same
   order, as build_topology().  Anything unusual (a slot of type <= 0, whose
   emission depends on LAMMPS's choice of list builder; a missing atom; an
   unexpected order) falls back to build_topology().
------------------------------------------------------------------------- */

void FAMTopologyLists::after_events(const std::vector<int> &touched, FixFAMReference *ref,
                              bool listcheck)
{
  int nout[NKIND] = {0, 0, 0, 0};
  bool ok = true;
  for (int k = 0; k < NKIND && ok; k++)
    if (has_style(force, k))
      ok = patch_kind(k, touched, list(neighbor, k), list_length(neighbor, k), nout[k]);

  if (!ok) {
    neighbor->build_topology();
    ref->invalidate_lists();
    return;
  }

  // point LAMMPS's lists at the patched buffers (patch_kind wrote the one that is not the
  // source); LAMMPS's next neighbor build points them back at its own storage
  int **old[NKIND] = {nullptr, nullptr, nullptr, nullptr};
  int nold[NKIND] = {0, 0, 0, 0};
  for (int k = 0; k < NKIND; k++) {
    if (!has_style(force, k)) continue;
    old[k] = list(neighbor, k);
    nold[k] = list_length(neighbor, k);
    list(neighbor, k) = tlist[k][(tlist[k][0] == old[k] && old[k]) ? 1 : 0];
    list_length(neighbor, k) = nout[k];
  }
  for (int k = 0; k < NCONF; k++)
    if (has_style(force, k))
      ref->patch_list(k, old[k], nold[k], truns[k], tnews[k]);

  if (!listcheck) return;

  // listcheck: the same lists as LAMMPS's own build, entry by entry, in order
  int **mine[NKIND];
  for (int k = 0; k < NKIND; k++) mine[k] = list(neighbor, k);
  neighbor->build_topology();
  for (int k = 0; k < NKIND; k++) {
    if (!has_style(force, k)) continue;
    const int width = list_width(k);
    int **built = list(neighbor, k);
    const int nbuilt = list_length(neighbor, k);
    int bad = (nbuilt != nout[k]) ? 0 : -1;
    for (int n = 0; bad < 0 && n < nout[k]; n++)
      for (int a = 0; a < width; a++)
        if (built[n][a] != mine[k][n][a]) bad = n;
    if (bad >= 0)
      error->one(FLERR,
                 "Fix fam/topology listcheck: patched {} list differs from build_topology() at "
                 "entry {} (lengths {} and {}) on step {}",
                 NAME[k], bad, nout[k], nbuilt, update->ntimestep);
    list(neighbor, k) = mine[k];
    list_length(neighbor, k) = nout[k];
  }
}

/* ----------------------------------------------------------------------
   one kind: src/nsrc with the blocks of the touched atoms re-emitted, into
   the own buffer that is not src; false if the patch cannot reproduce
   build_topology() (see above).  The entries between the touched blocks are
   copied as whole runs (the rows of both lists are contiguous), and the
   touched blocks are found by binary search on the owner, so the work is
   the copy plus O(touched log N): LAMMPS's own list is checked once for the
   owner order this needs, the own lists have it by construction.
------------------------------------------------------------------------- */

bool FAMTopologyLists::patch_kind(int k, const std::vector<int> &touched, int **src, int nsrc,
                                  int &nout)
{
  const int width = list_width(k);
  const int na = NATOM[k];
  const bool own_src = src && (tlist[k][0] == src || tlist[k][1] == src);
  const int b = (tlist[k][0] == src && src) ? 1 : 0;
  int **&dst = tlist[k][b];
  int &cap = tcap[k][b];
  std::vector<PatchRun> &runs = truns[k];
  std::vector<PatchNew> &news = tnews[k];
  runs.clear();
  news.clear();
  const int nlocal = atom->nlocal;
  const bool newton = force->newton_bond;
  const Arrays arr = arrays(atom, k);

  // rows one block of memory (memory->create/grow of LAMMPS and of this class)
  if (nsrc > 0 && src[nsrc - 1] != src[0] + (size_t) (nsrc - 1) * width) return false;
  auto owner = [&](int e) { return list_owner(k, src[e], newton); };
  if (!own_src) {
    int prev = -1;
    for (int e = 0; e < nsrc; e++) {
      const int o = owner(e);
      if (o < prev || o < 0 || o >= nlocal) return false;
      prev = o;
    }
  }

  // the new rows of the touched atoms, as NTopo*::build() emits them, into erows
  std::vector<int> &erows = terows;
  erows.clear();
  auto emit = [&](int i) -> bool {
    int row[5];
    for (int m = 0; m < arr.num[i]; m++) {
      if (arr.type[i][m] <= 0) return false;
      int idx[4];
      bool lowest = true;
      const int nmap = k == BOND ? 1 : na;    // a bond maps its partner only
      for (int a = 0; a < nmap; a++) {
        const int j = atom->map(arr.atom[a][i][m]);
        if (j < 0) return false;
        idx[a] = domain->closest_image(i, j);
      }
      if (k == BOND) {
        if (!newton && !(i < idx[0])) continue;
        row[0] = i;
        row[1] = idx[0];
        row[2] = arr.type[i][m];
      } else {
        for (int a = 0; a < na; a++) {
          row[a] = idx[a];
          if (idx[a] < i) lowest = false;
        }
        if (!newton && !lowest) continue;
        row[na] = arr.type[i][m];
      }
      erows.insert(erows.end(), row, row + width);
      news.push_back({-1, i, m});
    }
    return true;
  };

  // the block [lo, hi) of every touched atom in src and its new rows
  std::vector<Block> &blocks = tblocks;
  blocks.clear();
  int pos = 0, removed = 0;
  for (int t : touched) {
    int lo = pos, hi = nsrc;    // first entry with owner >= t
    while (lo < hi) {
      const int mid = lo + (hi - lo) / 2;
      if (owner(mid) < t) lo = mid + 1;
      else hi = mid;
    }
    hi = lo;
    while (hi < nsrc && owner(hi) == t) hi++;
    const int first = static_cast<int>(news.size());
    if (!emit(t)) return false;
    blocks.push_back({lo, hi, first, static_cast<int>(news.size()) - first});
    removed += hi - lo;
    pos = hi;
  }
  nout = nsrc - removed + static_cast<int>(news.size());
  if (nout > cap) {
    cap = nout + nout / 2 + 64;
    memory->grow(dst, cap, width, "fam/topology:tlist");
  }

  // runs between the blocks, then each block's new rows
  int n = 0;
  pos = 0;
  auto copy_run = [&](int from, int len) {
    if (len <= 0) return;
    memcpy(dst[n], src[from], sizeof(int) * (size_t) len * width);
    runs.push_back({from, n, len});
    n += len;
  };
  for (const Block &bl : blocks) {
    copy_run(pos, bl.lo - pos);
    for (int q = 0; q < bl.count; q++) {
      memcpy(dst[n], &erows[(size_t) (bl.first + q) * width], sizeof(int) * width);
      news[bl.first + q].to = n++;
    }
    pos = bl.hi;
  }
  copy_run(pos, nsrc - pos);
  return n == nout;
}
