"""Loaders for the digitised experimental data of Chapter 6 and Appendix A.4 (``data/*.csv``).

Each file starts with a provenance header of ``# key: value`` lines (``title``, ``source``,
``figure``, ``digitised``, ``abscissa``) and one ``# column: name | units | description`` line
per column; the loaders read that header, so the units and descriptions live with the numbers.
They return :class:`xarray.Dataset` objects over one dim ``point`` with a coordinate ``mu``
(fluid viscosity in Pa s) and every variable carrying ``units`` and ``long_name``; the header
lines are kept as global attributes.

Every loader takes an explicit path (the pipeline passes the ``data/`` files as declared
inputs); without one it reads the repository's ``data/`` folder.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = [
    "DATA_DIR",
    "FANG_YEN_FILE",
    "SZNITMAN_FILE",
    "GAGNON_FILE",
    "DataError",
    "POSITIVE_UNITS",
    "NON_NEGATIVE_UNITS",
    "read_table",
    "load_fang_yen",
    "load_sznitman",
    "load_gagnon",
    "load_speed_data",
]

#: the repository's data folder (src/undulate/analysis/ → repository root)
DATA_DIR = Path(__file__).resolve().parents[3] / "data"
FANG_YEN_FILE = "fang_yen_2010.csv"
SZNITMAN_FILE = "sznitman_2010.csv"
GAGNON_FILE = "gagnon.csv"

MPAS_TO_PAS = 1e-3
PROVENANCE_KEYS = ("title", "source", "figure", "digitised", "abscissa")

#: units of quantities that are physically positive (frequency, viscosity, length) and of those
#: that cannot be negative (a speed magnitude, an amplitude, an angle magnitude): a value outside
#: is refused with its file, line and column
POSITIVE_UNITS = frozenset({"Hz", "mPa s", "Pa s", "L0", "m", "mm", "um"})
NON_NEGATIVE_UNITS = frozenset({"mm/s", "1/L0", "deg"})


class DataError(ValueError):
    """A data file is malformed; the message starts with ``file:line[:column]``."""


def _resolve(path: str | os.PathLike | None, default_name: str) -> Path:
    path = Path(path) if path is not None else DATA_DIR / default_name
    if not path.exists():
        raise FileNotFoundError(f"experimental data file {path} not found")
    if not path.is_file():
        raise DataError(f"{path}: not a file")
    return path


def read_table(path: str | os.PathLike) -> xr.Dataset:
    """The columns of a ``data/`` file over dim ``point``, with units and provenance from its header.

    Raises :class:`DataError` (a ``ValueError``) naming the file, the line and, for a value, the
    column, if a column has no ``# column:`` line, a header line is malformed, a row has the wrong
    number of values, or a value is not a finite number or is physically impossible for its units
    (a frequency, viscosity or length <= 0, a negative speed, amplitude or angle magnitude), so a
    file can neither lose its units nor carry an impossible number silently.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    attrs: dict[str, str] = {"file": path.name}
    columns: dict[str, tuple[str, str]] = {}
    body = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            body.append((number, stripped))
            continue
        key, sep, value = stripped.lstrip("#").strip().partition(":")
        if not sep:
            raise DataError(f"{path}:{number}: header line is not 'key: value': {line!r}")
        key, value = key.strip(), value.strip()
        if key == "column":
            parts = [p.strip() for p in value.split("|")]
            if len(parts) != 3:
                raise DataError(f"{path}:{number}: expected 'column: name | units | description', got {line!r}")
            if parts[0] in columns:
                raise DataError(f"{path}:{number}: column {parts[0]!r} described twice")
            columns[parts[0]] = (parts[1], parts[2])
        else:
            attrs[key] = value
    if not body:
        raise DataError(f"{path}: no data rows")
    header_line, header = body[0]
    names = [n.strip() for n in header.split(",")]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise DataError(f"{path}:{header_line}: column(s) {duplicated} appear twice in the header row")
    missing = [n for n in names if n not in columns]
    if missing:
        raise DataError(f"{path}:{header_line}: columns {missing} have no '# column:' header line (units unknown)")
    if len(body) < 2:
        raise DataError(f"{path}: no data rows after the header row")
    values = np.array([_row(path, number, text, names, columns) for number, text in body[1:]], dtype=float)
    data = {
        name: xr.Variable("point", values[:, i], attrs={"units": columns[name][0], "long_name": columns[name][1]})
        for i, name in enumerate(names)
    }
    return xr.Dataset(data, coords={"point": np.arange(values.shape[0])}, attrs=attrs)


def _row(path: Path, number: int, text: str, names: list[str], columns: dict[str, tuple[str, str]]) -> list[float]:
    """One data row as floats, each value finite and physically possible for its column's units."""
    cells = text.split(",")
    if len(cells) != len(names):
        raise DataError(f"{path}:{number}: {len(cells)} values for the {len(names)} columns {names}")
    row = []
    for column, (name, cell) in enumerate(zip(names, cells), start=1):
        where = f"{path}:{number}:{column} (column {name!r})"
        try:
            value = float(cell)
        except ValueError:
            raise DataError(f"{where}: not a number: {cell.strip()!r}") from None
        if not math.isfinite(value):
            raise DataError(f"{where}: not a finite number: {cell.strip()!r}")
        units = columns[name][0]
        if units in POSITIVE_UNITS and not value > 0:
            raise DataError(f"{where}: a value in {units} must be > 0, got {value!r}")
        if units in NON_NEGATIVE_UNITS and value < 0:
            raise DataError(f"{where}: a value in {units} cannot be negative, got {value!r}")
        row.append(value)
    return row


def _viscosity(values_mpas: np.ndarray, long_name: str) -> xr.Variable:
    return xr.Variable(
        "point", np.asarray(values_mpas, dtype=float) * MPAS_TO_PAS, attrs={"units": "Pa s", "long_name": long_name}
    )


def _renamed(table: xr.Dataset, names: dict[str, str]) -> xr.Dataset:
    return table.rename({old: new for old, new in names.items() if old in table})


def load_fang_yen(path: str | os.PathLike | None = None) -> xr.Dataset:
    """Fang-Yen et al. (2010): wavelength [L0], frequency [Hz], amplitude [1/L0], attack_max [deg] vs ``mu``."""
    table = read_table(_resolve(path, FANG_YEN_FILE))
    log10_mu = table["log10_mu_mPas"].values
    ds = _renamed(table, {"frequency_Hz": "frequency", "attack_max_deg": "attack_max"}).drop_vars("log10_mu_mPas")
    ds = ds.assign_coords(mu=_viscosity(10.0**log10_mu, "fluid viscosity mu"))
    ds = ds.assign_coords(log10_mu=("point", log10_mu - 3.0, {"units": "1", "long_name": "log10(mu / Pa s)"}))
    return ds


def _mean_viscosity(table: xr.Dataset, columns: list[str]) -> xr.Variable:
    # the digitisations read each quantity at a slightly different abscissa; the thesis code
    # places each point at the mean of them (docs/CHOICES.md, Chapter 6 data)
    mean = np.mean([table[c].values for c in columns], axis=0)
    return _viscosity(mean, f"fluid viscosity mu (mean of {', '.join(columns)})")


def load_sznitman(path: str | os.PathLike | None = None) -> xr.Dataset:
    """Sznitman et al. (2010): speed [mm/s] and frequency [Hz] vs ``mu`` [Pa s]."""
    table = read_table(_resolve(path, SZNITMAN_FILE))
    mu = _mean_viscosity(table, ["mu_U_mPas", "mu_f_mPas"])
    ds = _renamed(table, {"speed_mm_s": "speed", "frequency_Hz": "frequency"})
    return ds.assign_coords(mu=mu)


def load_gagnon(path: str | os.PathLike | None = None) -> xr.Dataset:
    """Gagnon et al.: speed [mm/s], frequency [Hz], wave speed and amplitude vs ``mu`` [Pa s]."""
    table = read_table(_resolve(path, GAGNON_FILE))
    mu = _mean_viscosity(table, ["mu_U_mPas", "mu_f_mPas", "mu_c_mPas", "mu_A_mPas"])
    ds = _renamed(table, {"speed_mm_s": "speed", "frequency_Hz": "frequency", "amplitude_mm": "amplitude"})
    return ds.assign_coords(mu=mu)


def load_speed_data(sznitman: str | os.PathLike | None = None, gagnon: str | os.PathLike | None = None) -> xr.Dataset:
    """Both speed data sets pooled over dim ``point``, with a string coordinate ``study``."""
    parts = []
    for name, loader, path in (("Sznitman", load_sznitman, sznitman), ("Gagnon", load_gagnon, gagnon)):
        ds = loader(path)
        parts.append(
            xr.Dataset(
                {"speed": ds["speed"], "frequency": ds["frequency"]},
                coords={"mu": ds["mu"], "study": ("point", np.full(ds.sizes["point"], name))},
            )
        )
    pooled = xr.concat(parts, dim="point")
    pooled = pooled.assign_coords(point=np.arange(pooled.sizes["point"]))
    pooled["study"].attrs.update(long_name="source study", units="1")
    return pooled
