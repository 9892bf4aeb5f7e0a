"""GADGET-2 HDF5 snapshots (format 3), readable by yt's ``gadget_hdf5`` frontend.

All gas is ``PartType0``. Coordinates and velocities always have 3 columns (unused
axes are 0); the true dimension, domain and periodicity are kept in extra
``Header`` attributes so :func:`read_snapshot` restores them exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import h5py
import numpy as np

import isfaa
from isfaa.io.atomic import atomic_path
from isfaa.particles.particle_set import Domain, ParticleSet

# dataset name -> (mass, length, time) exponents of its unit, CGS unit string
_STANDARD_UNITS = MappingProxyType({
    "Coordinates": ((0, 1, 0), "cm"),
    "Velocities": ((0, 1, -1), "cm/s"),
    "Masses": ((1, 0, 0), "g"),
    "Density": ((1, -3, 0), "g/cm^3"),
    "InternalEnergy": ((0, 2, -2), "erg/g"),
    "SmoothingLength": ((0, 1, 0), "cm"),
})
_EXTRA_UNITS = MappingProxyType({
    "Pressure": ((1, -1, -2), "dyn/cm^2"),
    "SoundSpeed": ((0, 1, -1), "cm/s"),
    "Acceleration": ((0, 1, -2), "cm/s^2"),
    "Potential": ((0, 2, -2), "erg/g"),
    "VelocityDivergence": ((0, 0, -1), "1/s"),
})
_FIXED_UNITS = MappingProxyType({"ParticleIDs": "dimensionless", "Temperature": "K",
                                 "AccretedMassFraction": "dimensionless", "ViscosityAlpha": "dimensionless",
                                 "ElectronFraction": "dimensionless", "MeanMassNumber": "dimensionless",
                                 "MassFractions": "dimensionless"})
# ParticleSet attribute -> dataset name (ids handled separately)
_FIELD_DATASETS = (("pos", "Coordinates"), ("vel", "Velocities"), ("mass", "Masses"),
                   ("rho", "Density"), ("u", "InternalEnergy"), ("h", "SmoothingLength"))
_RESERVED = frozenset(_STANDARD_UNITS) | {"ParticleIDs"}
_VECTOR_EXTRAS = frozenset({"Acceleration"})  # stored with 3 columns in any dimension, as Coordinates
_HEADER_REQUIRED = ("NumPart_ThisFile", "NumPart_Total_HighWord", "Time", "Dimension",
                    "Periodic", "DomainLo", "DomainHi")


@dataclass(frozen=True)
class SnapshotUnits:
    """Code units of a snapshot in CGS; ``system`` is ``"code"`` or ``"cgs"``."""

    length_cm: float = 1.0
    mass_g: float = 1.0
    velocity_cm_per_s: float = 1.0
    system: str = "code"

    @classmethod
    def cgs(cls) -> "SnapshotUnits":
        return cls(1.0, 1.0, 1.0, "cgs")

    @property
    def time_s(self) -> float:
        return self.length_cm / self.velocity_cm_per_s

    def factor(self, mass: int, length: int, time: int) -> float:
        """CGS value of the code unit with the given (mass, length, time) exponents."""
        return self.mass_g**mass * self.length_cm**length * self.time_s**time

    def unit_base(self) -> dict[str, float]:
        """The ``unit_base`` dict for ``yt.load`` (yt ignores header unit attributes)."""
        return {"UnitLength_in_cm": self.length_cm, "UnitMass_in_g": self.mass_g,
                "UnitVelocity_in_cm_per_s": self.velocity_cm_per_s,
                "UnitEnergy_in_cgs": self.factor(1, 2, -2)}


@dataclass
class Snapshot:
    """Contents of one snapshot file."""

    particles: ParticleSet
    domain: Domain
    time: float
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    units: SnapshotUnits = field(default_factory=SnapshotUnits)


def snapshot_name(index: int) -> str:
    """File name of snapshot ``index``: ``snap_0000.hdf5``."""
    if index < 0:
        raise ValueError(f"snapshot index must be >= 0, got {index}")
    return f"snap_{index:04d}.hdf5"


def _unit_attrs(name: str, units: SnapshotUnits) -> tuple[float, str, str]:
    """(to_cgs, units, cgs_units) for dataset ``name``; unknown extras get NaN."""
    if name in _FIXED_UNITS:
        return 1.0, _FIXED_UNITS[name], _FIXED_UNITS[name]
    spec = _STANDARD_UNITS.get(name) or _EXTRA_UNITS.get(name)
    if spec is None:
        return math.nan, "unknown", "unknown"
    exps, cgs_str = spec
    if units.system == "cgs":
        return 1.0, cgs_str, cgs_str
    return units.factor(*exps), "code", cgs_str


def _write_dataset(group: h5py.Group, name: str, data: np.ndarray, units: SnapshotUnits) -> None:
    dset = group.create_dataset(name, data=data)
    to_cgs, unit_str, cgs_str = _unit_attrs(name, units)
    dset.attrs["to_cgs"] = to_cgs
    dset.attrs["units"] = unit_str
    dset.attrs["cgs_units"] = cgs_str


def _pad3(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], 3), dtype=np.float64)
    out[:, : a.shape[1]] = a
    return out


def _write_header(header: h5py.Group, n: int, domain: Domain, time: float, units: SnapshotUnits) -> None:
    counts = np.zeros(6, np.uint32)
    high = np.zeros(6, np.uint32)
    counts[0], high[0] = n & 0xFFFFFFFF, n >> 32
    a = header.attrs
    a["NumPart_ThisFile"] = counts
    a["NumPart_Total"] = counts
    a["NumPart_Total_HighWord"] = high
    a["MassTable"] = np.zeros(6, np.float64)
    a["Time"] = float(time)
    a["Redshift"] = 0.0
    a["BoxSize"] = float(np.max(domain.size))
    a["NumFilesPerSnapshot"] = np.int32(1)
    a["Omega0"] = 0.0
    a["OmegaLambda"] = 0.0
    a["HubbleParam"] = 1.0
    for flag in ("Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"):
        a[flag] = np.int32(0)
    a["Flag_DoublePrecision"] = np.int32(1)
    a["Dimension"] = np.int32(domain.dim)
    a["Periodic"] = np.asarray(domain.periodic, dtype=np.int32)
    a["DomainLo"] = np.asarray(domain.lo, dtype=np.float64)
    a["DomainHi"] = np.asarray(domain.hi, dtype=np.float64)
    a["isfaa_version"] = str(isfaa.__version__)
    a["UnitLength_in_cm"] = float(units.length_cm)
    a["UnitMass_in_g"] = float(units.mass_g)
    a["UnitVelocity_in_cm_per_s"] = float(units.velocity_cm_per_s)
    a["Units"] = str(units.system)


def _check_inputs(path: Path, particles: ParticleSet, domain: Domain, extra: dict, units: SnapshotUnits) -> None:
    if particles.dim != domain.dim or not 1 <= domain.dim <= 3:
        raise ValueError(f"{path}: particle dimension {particles.dim} vs domain dimension {domain.dim}")
    if units.system not in ("code", "cgs"):
        raise ValueError(f"{path}: units.system must be 'code' or 'cgs', got {units.system!r}")
    if particles.n and particles.ids.min() < 0:
        raise ValueError(f"{path}: negative particle ids cannot be stored as GADGET uint64 ParticleIDs")
    for name, arr in extra.items():
        if name in _RESERVED or not name or "/" in name:
            raise ValueError(f"{path}: extra field name {name!r} is reserved or invalid")
        if np.shape(arr)[:1] != (particles.n,):
            raise ValueError(f"{path}: extra field {name!r} has shape {np.shape(arr)}, expected ({particles.n}, ...)")


def write_snapshot(path, particles: ParticleSet, domain: Domain, time: float, *,
                   units: SnapshotUnits, extra: dict[str, np.ndarray] | None = None,
                   species: tuple[str, ...] | None = None) -> None:
    """Write ``particles`` as a GADGET-2 HDF5 snapshot at ``path``, atomically.  Where the
    particles carry mass fractions (``xmass``) they are the dataset ``MassFractions``, one
    column per nuclide of ``species``, named in its attribute ``Species`` and in the Header's
    ``MassFractionSpecies``."""
    path = Path(path)
    extra = dict(extra or {})
    if particles.xmass is not None:
        if species is None or len(species) != particles.xmass.shape[1]:
            raise ValueError(f"{path}: mass fractions of {particles.xmass.shape[1]} species need their names, "
                             f"got {species!r}")
        extra["MassFractions"] = particles.xmass
    _check_inputs(path, particles, domain, extra, units)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        _write_header(f.create_group("Header"), particles.n, domain, time, units)
        if particles.xmass is not None:
            f["Header"].attrs["MassFractionSpecies"] = np.array(species, dtype="S")
        gas = f.create_group("PartType0")
        for attr, name in _FIELD_DATASETS:
            data = getattr(particles, attr)
            _write_dataset(gas, name, _pad3(data) if data.ndim == 2 else data, units)
        _write_dataset(gas, "ParticleIDs", particles.ids.astype(np.uint64), units)
        for name, arr in extra.items():
            arr = np.asarray(arr)
            _write_dataset(gas, name, _pad3(arr) if name in _VECTOR_EXTRAS else arr, units)
        if particles.xmass is not None:
            gas["MassFractions"].attrs["Species"] = np.array(species, dtype="S")


def _require(path: Path, container, keys, what: str) -> None:
    for key in keys:
        if key not in container:
            raise ValueError(f"{path} is not an isfaa GADGET snapshot: missing {what} '{key}'")


def _read_units(path: Path, attrs) -> SnapshotUnits:
    _require(path, attrs, ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s", "Units"),
             "Header attribute")
    system = attrs["Units"]
    system = system.decode() if isinstance(system, bytes) else str(system)
    return SnapshotUnits(float(attrs["UnitLength_in_cm"]), float(attrs["UnitMass_in_g"]),
                         float(attrs["UnitVelocity_in_cm_per_s"]), system)


def read_snapshot(path) -> Snapshot:
    """Read a snapshot written by :func:`write_snapshot`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"snapshot file {path} does not exist")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not an isfaa GADGET snapshot: not an HDF5 file")
    with h5py.File(path, "r") as f:
        _require(path, f, ("Header", "PartType0"), "group")
        attrs, gas = f["Header"].attrs, f["PartType0"]
        _require(path, attrs, _HEADER_REQUIRED, "Header attribute")
        _require(path, gas, [name for _, name in _FIELD_DATASETS] + ["ParticleIDs"], "PartType0 dataset")
        dim = int(attrs["Dimension"])
        n = int(attrs["NumPart_ThisFile"][0]) + (int(attrs["NumPart_Total_HighWord"][0]) << 32)
        if gas["Coordinates"].shape != (n, 3):
            raise ValueError(f"{path}: Coordinates shape {gas['Coordinates'].shape}, expected ({n}, 3)")
        cols = {name: gas[name][()] for _, name in _FIELD_DATASETS}
        for name in ("Coordinates", "Velocities"):
            cols[name] = cols[name][:, :dim]
        fields = {attr: cols[name] for attr, name in _FIELD_DATASETS}
        if "MassFractions" in gas:
            fields["xmass"] = gas["MassFractions"][()]
        particles = ParticleSet(**fields, ids=gas["ParticleIDs"][()].astype(np.int64))
        domain = Domain(np.array(attrs["DomainLo"], np.float64).reshape(dim),
                        np.array(attrs["DomainHi"], np.float64).reshape(dim),
                        np.array(attrs["Periodic"]).astype(bool).reshape(dim))
        extra = {name: gas[name][()] for name in gas if name not in _RESERVED and name != "MassFractions"}
        return Snapshot(particles, domain, float(attrs["Time"]), extra, _read_units(path, attrs))
