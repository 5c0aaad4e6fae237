"""FAM for LAMMPS: the Flexible Aggregate Model (Zywczyk, Moskal, Przekop) as LAMMPS styles.

Sub-modules
-----------
reference   numpy reference implementation of every FAM energy and force term
topology    enumeration of tees, torsions and inversions from a bond graph
datafile    LAMMPS data files (units nano, atom_style molecular) read and write
lmp         starting LAMMPS from Python with the FAM plugin loaded
params      material data and Table 1 cases -> LAMMPS coefficients
"""

__version__ = "0.1.0"
