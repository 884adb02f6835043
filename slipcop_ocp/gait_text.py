"""The one-line text of a gait result: printed by the CLI (``solve``, ``shoot``) and quoted
by the report (its Table 1 records), so both say the same."""

from __future__ import annotations


def gait_summary(result) -> str:
    """One line: method, model, apex conditions, status, iterations, time, stiffness, the
    COP speeds (SLIP_COP), the left stiffness and apex offset (a stride), the verification
    residual and the failure, if any."""
    mu = "" if result.mu is None else f" mu={result.mu}"
    line = (f"{result.method} {result.model}{mu} apex_speed={result.apex_speed:g} "
            f"apex_height={result.apex_height:g}: {result.status} ({result.solver_status}, "
            f"{result.iterations} it, {result.solve_time_s:.3f} s) k={result.stiffness:.6f}")
    if result.model == "slip_cop":
        line += (f" fd_apex={result.cop_speed_apex:.6f} "
                 f"fd_touchdown={result.cop_speed_touchdown:.6f}")
    if result.legs:  # a stride (unequal legs)
        si = result.legs.get("symmetry_index", {}).get("step_length_m")
        line += (f" k_left={result.legs['left']['stiffness']:.6f} "
                 f"apex_offset={result.legs['apex_offset']:.3e}"
                 + (f" SI_step_length={si:.4f}" if si is not None else ""))
    ver = result.verification or {}
    if ver.get("periodicity_residual") is not None:
        line += f" residual={ver['periodicity_residual']:.1e}"
    if result.failure:
        line += f" [{result.failure}]"
    return line
