"""The pipeline layer: sweep language, point identity and chunking, jobs, aggregation, io, provenance.

Importing the package registers the gait rules of :mod:`undulate.analysis.gaits` into the sweep
language, which itself knows no analysis.
"""

from ..analysis.gaits import GAIT_RULES
from .sweeps import register_derived


def register_gait_rules() -> None:
    for name, rule in GAIT_RULES.items():
        register_derived(name)(rule)


register_gait_rules()
