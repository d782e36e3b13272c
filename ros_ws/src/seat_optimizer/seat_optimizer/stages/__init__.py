"""The stages of an optimization run, in order (each a function of the run's context and
the stages before it): sample -> assess -> infill -> search -> verify -> decide ->
hypervolume -> report.
"""

from .assess import Assessment, assess
from .context import RunContext, RunSeeds, Tracker
from .decide import Decision, decide
from .hypervolume import hypervolume_report
from .infill import InfillResult, Pool, infill
from .report import report
from .sample import Samples, sample
from .search import Proposals, final_search, search, start_designs
from .verify import Verified, verify

__all__ = [
    "Assessment",
    "Decision",
    "InfillResult",
    "Pool",
    "Proposals",
    "RunContext",
    "RunSeeds",
    "Samples",
    "Tracker",
    "Verified",
    "assess",
    "decide",
    "final_search",
    "hypervolume_report",
    "infill",
    "report",
    "sample",
    "search",
    "start_designs",
    "verify",
]
