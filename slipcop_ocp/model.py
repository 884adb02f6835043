"""Equations of motion of SLIP and SLIP_COP (paper eqs 3-6), non-dimensional.

Convention (the paper's): lengths are in units of the rest leg length L0, time in
units of sqrt(L0/g), forces in units of body weight m g, so gravity is 1 and the
relative stiffness is ``k = k_d L0 / (m g)``.

The functions here are written once for both numeric (float / numpy) and symbolic
(CasADi SX/MX) arguments: they use only arithmetic and ``** 0.5``. The collocation
transcription and the event-driven simulator therefore integrate the very same
equations; they differ only in the numerical method.

State of a phase: the COM ``x, xd, y, yd`` followed, for each leg in stance, by its
COP position and speed ``f, fd``. A leg in swing carries no state (it is massless
and its COP is placed anew at touchdown).
"""

from __future__ import annotations

from dataclasses import dataclass

COM_STATES = ("x", "xd", "y", "yd")
LEGS = ("r", "l")


def leg_length(x, y, f):
    """Length of a stance leg from its COP ``(f, 0)`` to the COM ``(x, y)``."""
    return ((x - f) ** 2 + y**2) ** 0.5


def leg_force(k, x, y, f):
    """Spring force ``F = k (1 - L)`` along the leg (positive when compressed)."""
    return k * (1 - leg_length(x, y, f))


@dataclass(frozen=True)
class Phase:
    """One contact phase of the step: which legs are in stance.

    Parameters
    ----------
    name : str
        ``"single_stance_1"``, ``"double_stance"`` or ``"single_stance_2"``.
    stance : tuple of str
        Legs in stance, ``"r"`` and/or ``"l"``, in state order.
    """

    name: str
    stance: tuple

    @property
    def state_names(self) -> tuple:
        cop = tuple(n for leg in self.stance for n in (f"f_{leg}", f"fd_{leg}"))
        return COM_STATES + cop

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def index(self, name: str) -> int:
        return self.state_names.index(name)


# Apex -> touchdown of the left leg -> lift-off of the right leg -> next apex.
STEP_PHASES = (
    Phase("single_stance_1", ("r",)),
    Phase("double_stance", ("r", "l")),
    Phase("single_stance_2", ("l",)),
)


def per_leg(value, leg):
    """``value[leg]`` for a per-leg mapping (unequal legs), else ``value`` (one for both)."""
    return value[leg] if isinstance(value, dict) else value


def stance_dynamics(phase: Phase, state, k, mu, cop_moves: bool):
    """Right-hand side ``d state / dt`` of a phase (paper eqs 3-6).

    Parameters
    ----------
    phase : Phase
    state : sequence
        Phase state, ordered as ``phase.state_names``.
    k : float, symbolic, or dict
        Relative leg stiffness ``k L0 / (m g)``; ``{"r": k_r, "l": k_l}`` for unequal legs.
    mu : float or dict
        COP mode (``{"r": .., "l": ..}`` per leg): 0 constant COP speed, 1 COP
        accelerated by the fore-aft GRF (``fdd = mu F (x - f) / L``).
    cop_moves : bool
        False for SLIP (fixed pivot, ``fd = 0`` and ``fdd = 0``).

    Returns
    -------
    list
        Derivatives in the order of ``phase.state_names``.
    """
    x, xd, y, yd = state[0], state[1], state[2], state[3]
    xdd = 0
    ydd = -1
    cop_rates = []
    for i, leg in enumerate(phase.stance):
        f, fd = state[4 + 2 * i], state[5 + 2 * i]
        length = leg_length(x, y, f)
        force = per_leg(k, leg) * (1 - length)
        fx = force * (x - f) / length
        xdd = xdd + fx
        ydd = ydd + force * y / length
        fdd = per_leg(mu, leg) * fx if cop_moves else 0 * fx
        cop_rates += [fd, fdd]
    return [xd, xdd, yd, ydd] + cop_rates


def leg_forces(phase: Phase, state, k):
    """Leg force magnitudes ``{leg: F}`` of the legs in stance (``k`` one or per leg)."""
    x, y = state[0], state[2]
    return {
        leg: leg_force(per_leg(k, leg), x, y, state[4 + 2 * i])
        for i, leg in enumerate(phase.stance)
    }
