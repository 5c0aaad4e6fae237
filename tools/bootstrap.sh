#!/usr/bin/env bash
# One-step, idempotent set-up of FAM for LAMMPS on a fresh machine:
#   - a virtual environment .venv at the repository root with the pinned
#     lammps wheel (MPICH from PyPI), numpy/scipy/MDAnalysis/... and the
#     fam package (editable, from python/);
#   - the FAM plugin built with CMake into build/ and installed as
#     .venv/lib/fam-plugins/famplugin.so;
#   - .venv/bin/activate extended so that lmp and the lammps module find the
#     plugin (LAMMPS_PLUGIN_PATH) and MPICH's libmpi.so.12 (LD_LIBRARY_PATH).
# Re-running it only rebuilds what changed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
exec 9>"${TMPDIR:-/tmp}/fam-bootstrap-$(echo "$ROOT" | sha1sum | cut -c1-12).lock"
flock 9  # concurrent bootstraps of one checkout build one at a time
VENV="$ROOT/.venv"
PY="${FAM_BOOTSTRAP_PYTHON:-python3}"
log() { printf '[bootstrap] %s\n' "$*" >&2; }

if [ ! -x "$VENV/bin/python" ]; then
  log "creating $VENV"
  "$PY" -m venv "$VENV"
fi
stamp="$VENV/.fam-requirements.sha"
want="$(sha256sum "$ROOT/tools/requirements.txt" "$ROOT/python/pyproject.toml" | sha256sum | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  log "installing pinned Python packages"
  "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
  "$VENV/bin/python" -m pip install -q -r "$ROOT/tools/requirements.txt"
  "$VENV/bin/python" -m pip install -q --no-deps -e "$ROOT/python"
  echo "$want" > "$stamp"
fi

log "building the FAM plugin"
cmake -S "$ROOT" -B "$ROOT/build" -DFAM_LAMMPS=wheel -DFAM_PYTHON="$VENV/bin/python" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$ROOT/build" -j "$(nproc)" >/dev/null
mkdir -p "$VENV/lib/fam-plugins"
# install by rename: overwriting the file in place crashes processes that have it loaded
cp -f "$ROOT/build/famplugin.so" "$VENV/lib/fam-plugins/.famplugin.so.tmp.$$"
mv -f "$VENV/lib/fam-plugins/.famplugin.so.tmp.$$" "$VENV/lib/fam-plugins/famplugin.so"

# environment for lmp / the lammps module (kept idempotent by a marker)
marker="# >>> FAM for LAMMPS >>>"
if ! grep -qF "$marker" "$VENV/bin/activate"; then
  cat >> "$VENV/bin/activate" <<ACT
$marker
export LAMMPS_PLUGIN_PATH="\$VIRTUAL_ENV/lib/fam-plugins\${LAMMPS_PLUGIN_PATH:+:\$LAMMPS_PLUGIN_PATH}"
export LD_LIBRARY_PATH="\$VIRTUAL_ENV/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
# <<< FAM for LAMMPS <<<
ACT
fi
log "ready: . .venv/bin/activate"
