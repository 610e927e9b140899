"""Command line: ``python -m undulate simulate [--preset NAME] [--set KEY=VALUE ...] [--out F.nc] [--kinematics]``
and ``python -m undulate cache verify RESULTS_DIR [--configfile ...] [--dry-run]`` (undulate.pipeline.cache).

Prints one line of JSON with the last-period scalars (with ``--kinematics`` also the body-wave
kinematics of ``analysis.waves.point_kinematics``, their NaN reasons under ``kinematics_notes``).  Exit status: 0 on success,
2 for invalid arguments or parameters (nothing is written), and for a run whose result arrays
cannot fit in memory (refused before anything is allocated), 3 if the simulation diverged.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Sequence

from .model.parameters import PRESETS, ParameterError, Parameters, make_parameters, output_bytes, parameter_names

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3

JSON_KEYS = (
    "U",
    "U_signed",
    "W",
    "D_I",
    "D_F",
    "power_balance_error",
    "energy_balance_error",
    "R_final",
    "wall_time_s",
    "retries",
    "dt_used",
    "status",
    "message",
)


def _parse_assignment(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    if not key:
        raise argparse.ArgumentTypeError(f"empty key in {text!r}")
    return key.strip(), value.strip()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m undulate", description="Planar undulating Cosserat rod in RFT fluid."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="run one simulation and print its scalars as JSON")
    sim.add_argument("--preset", choices=sorted(PRESETS), help="named parameter set")
    sim.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        type=_parse_assignment,
        metavar="KEY=VALUE",
        help=f"override a parameter; keys: {' '.join(parameter_names())}",
    )
    sim.add_argument("--out", type=Path, help="write the full result as netCDF (atomically)")
    sim.add_argument(
        "--kinematics",
        action="store_true",
        help="add the body-wave kinematics (f, A, phase lag, λ, ψ, u_T; analysis.waves) to the JSON",
    )
    sub.add_parser(
        "cache",
        add_help=False,
        help="check the cached point files of a results directory (cache verify RESULTS_DIR --help)",
    )
    return parser


def available_memory() -> int:
    """Bytes of memory this process may still allocate (MemAvailable, else the physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 2**63


def check_size(params: Parameters, available: int | None = None) -> None:
    """Refuse, before anything is allocated, a run whose result arrays cannot fit in memory
    (:func:`undulate.model.parameters.output_bytes`), naming the parameter that makes it so."""
    need = output_bytes(params)
    available = available_memory() if available is None else available
    if need <= available:
        return
    steps = params.T / params.dt
    samples = steps / max(1.0, round(params.dt_report / params.dt))
    default = Parameters()
    growth = {
        "N": params.N / default.N,
        "T": params.T / default.T,
        "dt_report": (default.dt_report / params.dt_report) if samples > steps / 10 else 0.0,
        "dt": (default.dt / params.dt) ** 0.5,
    }
    culprit = max(growth, key=growth.get)
    fix = {
        "N": "lower N",
        "T": "lower T",
        "dt_report": "raise dt_report",
        "dt": "raise dt (the energy series keep every time step)",
    }[culprit]
    raise ParameterError(
        culprit,
        f"the run needs {need / 2**30:,.1f} GiB for its results ({samples + 1:,.0f} "
        f"output times x N = {params.N:,} nodes, {steps:,.0f} time steps) but "
        f"{available / 2**30:,.1f} GiB of memory is available; {fix}",
    )


def simulate_command(
    preset: str | None, assignments: Sequence[tuple[str, str]], out: Path | None, kinematics: bool = False
) -> tuple[int, dict]:
    """Run the ``simulate`` command; returns (exit status, JSON record)."""
    from .model.results import SimulationFailure
    from .model.solver import simulate_batch
    from .pipeline.io import clean_nonfinite

    overrides: dict[str, str] = {}
    for key, value in assignments:
        if key in overrides:
            raise ParameterError(key, "given more than once")
        overrides[key] = value
    params = make_parameters(preset, **overrides)
    check_size(params)
    if out is not None:
        if out.suffix != ".nc":
            raise ParameterError("out", f"output file must end in .nc, got {str(out)!r}")
        if not out.parent.exists():
            raise ParameterError("out", f"directory {str(out.parent)!r} does not exist")
    result = simulate_batch([params])[0]
    scalars = result.scalars()
    record = {key: scalars[key] for key in JSON_KEYS if key in scalars}
    record["R_final"] = [scalars["R_final2"], scalars["R_final3"]]
    if kinematics:
        from .analysis.waves import point_kinematics

        values = point_kinematics(result.to_dataset())  # a failure's dataset gives NaN with the reason
        record["kinematics_notes"] = values.pop("notes")
        record.update(values)
    if isinstance(result, SimulationFailure):
        record["t_reached"] = result.t_reached
        record["parameters"] = params.to_dict()
        return EXIT_DIVERGED, clean_nonfinite(record)
    if out is not None:
        from .pipeline.io import write_netcdf

        write_netcdf(out, result.to_dataset())
    return 0, clean_nonfinite(record)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["cache"]:
        from .pipeline.cache import main as cache_main

        return cache_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "simulate":
        try:
            status, record = simulate_command(args.preset, args.assignments, args.out, args.kinematics)
        except ParameterError as err:
            print(f"error: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except MemoryError:  # the size check above is an estimate; never a traceback
            print("error: out of memory for this run; lower N or T, or raise dt or dt_report", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(json.dumps(record))
        if status == EXIT_DIVERGED:
            print(
                f"error: simulation diverged at t = {record.get('t_reached')}: {record.get('message')}", file=sys.stderr
            )
        return status
    parser.error(f"unknown command {args.command!r}")
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
