"""The studies layer: what to simulate. A default scenario for any robot, the paper's
protocol, and sweeps of many cases; built on the model, laws, controller and sim layers.
"""

from .executors import run_sweep
from .scenario import Scenario, ScenarioParts, build_scenario, simulate_scenario
from .sweep import grid, simulate_case

__all__ = [
    "Scenario",
    "ScenarioParts",
    "build_scenario",
    "grid",
    "run_sweep",
    "simulate_case",
    "simulate_scenario",
]
