"""The paper's Table 1: its printed values, the independent values of issue 2, the three
gaits solved from the shipped configs, and rule "table1"'s tolerance by re-solving them at
the ends of the rounding of each printed input."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from .config import load_config, shipped_configs_dir
from .solver import GaitSolver, solve
from .verdicts import half_unit

TABLE1_CONFIGS = {"SLIP": "table1_slip.yaml", "SLIP_COP, mu = 0": "table1_slipcop_mu0.yaml",
                  "SLIP_COP, mu = 1": "table1_slipcop_mu1.yaml"}
# The paper's Table 1 as printed (strings: their digits set the rounding the verdict allows).
TABLE1_PAPER = {
    "SLIP": {"stiffness": "28.67", "apex.speed": "0.335", "apex.height": "0.986",
             "touchdown_angle_deg": "76.33"},
    "SLIP_COP, mu = 0": {"stiffness": "13.39", "apex.speed": "0.335", "apex.height": "0.986",
                         "touchdown_angle_deg": "76.33", "cop.apex_speed": "0.105"},
    "SLIP_COP, mu = 1": {"stiffness": "11.48", "apex.speed": "0.335", "apex.height": "0.986",
                         "touchdown_angle_deg": "76.33", "cop.apex_speed": "0.087"},
}
TABLE1_PAPER_K = {label: float(t["stiffness"]) for label, t in TABLE1_PAPER.items()}
# Table 1 stiffness (and touchdown COP speed) computed independently of this package: the
# event-driven shooting code quoted in issue 2 (rtol 1e-10), digits as printed there.
TABLE1_INDEPENDENT = {"SLIP": (28.5619, None), "SLIP_COP, mu = 0": (13.4358, None),
                      "SLIP_COP, mu = 1": (11.6116, 0.18818)}
TABLE1_INDEPENDENT_SOURCE = "issue 2: independent event-driven shooting code, rtol 1e-10"
# a perturbed Table 1 solve that moves k by more than this has left the branch
_BRANCH_JUMP = 1.0


def table1_configs_dir() -> Path:
    return shipped_configs_dir()


@lru_cache(maxsize=len(TABLE1_CONFIGS))
def table1_solver(path) -> GaitSolver:
    """One gait solver per Table 1 config (its NLP built once per process): the Table 1
    solve, rule "table1"'s re-solves, the Fig. 5 height branches and the theta0 check
    all keep the config's structure."""
    return GaitSolver(load_config(path))


def solve_table1(configs_dir=None) -> dict:
    """The three Table 1 gaits, solved from the shipped configs."""
    folder = Path(configs_dir) if configs_dir else table1_configs_dir()
    return {label: solve(load_config(folder / name), solver=table1_solver(str(folder / name)))
            for label, name in TABLE1_CONFIGS.items() if (folder / name).exists()}


def table1_tolerances(table1, configs_dir=None) -> dict:
    """Rule "table1": per model, the tolerance on k its printed digits allow.

    Half a unit in k's last printed digit plus, for each printed input p of the paper's
    Table 1, ``|k(p + h) - k(p - h)| / 2`` with h half a unit in p's last printed digit
    (re-solved from the shipped config with ``--set``-style overrides, by one solver per
    model warm-started from its Table 1 gait: the perturbations keep the structure). A
    model whose perturbed solve fails or jumps to another branch gets None.

    Returns
    -------
    dict
        ``{model label: tolerance or None}``; also ``{label + " inputs": {key: dk}}``.
    """
    folder = Path(configs_dir) if configs_dir else table1_configs_dir()
    out = {}
    for label, g in table1.items():
        printed = TABLE1_PAPER.get(label)
        path = folder / TABLE1_CONFIGS.get(label, "")
        if printed is None or not path.is_file() or not g.converged:
            out[label] = None
            continue
        solver = table1_solver(str(path))
        tol, parts = half_unit(printed["stiffness"]), {}
        for key, text in printed.items():
            if key == "stiffness":
                continue
            h, ks = half_unit(text), []
            for sign in (1, -1):
                r = solver.solve(load_config(path, [f"{key}={float(text) + sign * h!r}"]),
                                 warm_start=g.warm_start)
                ks.append(r.stiffness if r.converged else math.nan)
            dk = abs(ks[0] - ks[1]) / 2
            if not np.isfinite(dk) or max(abs(k - g.stiffness) for k in ks) > _BRANCH_JUMP:
                tol = None
                break
            parts[key] = dk
            tol += dk
        out[label] = tol
        out[f"{label} inputs"] = parts
    return out


__all__ = ["TABLE1_CONFIGS", "TABLE1_PAPER", "TABLE1_PAPER_K", "TABLE1_INDEPENDENT",
           "TABLE1_INDEPENDENT_SOURCE", "table1_configs_dir", "solve_table1",
           "table1_tolerances", "table1_solver"]
