"""slipcop_ocp: periodic walking gaits of SLIP and SLIP_COP by direct collocation.

The data flow, one module each: config -> model/gait -> transcription -> solve ->
verify -> (metrics, plots). All quantities are non-dimensional as in the paper
(lengths / L0, time / sqrt(L0/g), forces / m g) unless a name carries a unit.
"""

__version__ = "0.1.0"

from .config import Config, ConfigError, load_config  # noqa: E402
from .result import GaitResult, load_result  # noqa: E402
from .shooting import ShootingSolver, shoot  # noqa: E402
from .solver import GaitSolver, solve  # noqa: E402
from .sweep import sweep  # noqa: E402
from .verify import verify  # noqa: E402

__all__ = ["Config", "ConfigError", "GaitResult", "GaitSolver", "load_config", "load_result",
           "solve", "sweep", "verify", "__version__", "ShootingSolver", "shoot"]
