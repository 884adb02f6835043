"""Two continuation parameters: two config keys moving the conditions of a gait together.

A curve of special points lives in a plane of two config keys ``(lam1, lam2)`` (e.g.
``apex.speed`` and ``apex.height``). :class:`ParameterPair` composes two one-key maps
(:class:`~slipcop_ocp.branches.parameters.ParameterMap`) rather than repeating them: the
values and ``lam1``-derivatives come from the map of the first key over the config with
the second key at ``lam2``, the ``lam2``-derivatives from the map of the second key over
the config with the first at ``lam1``. Both give the same values (each map sets only its
own key; everything else, Table 2 relations included, follows from the config), so one
filling of the transcription's vectors by name serves both derivatives.
"""

from __future__ import annotations

from ..branches.parameters import CONTINUATION_PARAMETERS, ParameterMap
from ..config import Config, ConfigError


class ParameterPair:
    """``config`` with two keys as the parameters ``(lam1, lam2)``.

    Parameters
    ----------
    config : Config
        The base config; every other condition stays at its value.
    first, second : str
        Distinct keys of ``allowed`` (config units).
    allowed : tuple of str
        The keys this kind of branch offers.

    Raises
    ------
    ConfigError
        A key not in ``allowed``, or the same key twice (the option ``--parameters``).
    """

    def __init__(self, config: Config, first: str, second: str,
                 allowed: tuple = CONTINUATION_PARAMETERS):
        for key in (first, second):
            if key not in allowed:
                raise ConfigError(config.source, "--parameters", f"unknown key {key!r}",
                                  " | ".join(allowed))
        if first == second:
            raise ConfigError(config.source, "--parameters", f"{first!r} twice",
                              "two different keys")
        self.config, self.first, self.second, self.allowed = config, first, second, allowed
        self._maps = None  # ((lam1, lam2), maps): a corrector step asks several times

    def _map(self, config: Config, key: str) -> ParameterMap:
        return ParameterMap(config, key, allowed=self.allowed)

    def value(self, config: Config | None = None) -> float:
        """The second key's value in a config (default: the base config)."""
        return self._map(config or self.config, self.second).value()

    def with_second(self, lam2: float) -> Config:
        """The base config with the second key at ``lam2`` (the first as configured)."""
        return self._map(self.config, self.second).config_at(lam2)

    def config_at(self, lam1: float, lam2: float) -> Config:
        """The base config with both keys set."""
        return self._map(self.with_second(lam2), self.first).config_at(lam1)

    def maps(self, lam1: float, lam2: float) -> tuple[ParameterMap, ParameterMap]:
        """The map of the first key at the second's ``lam2``, and of the second key at the
        first's ``lam1``."""
        key = (float(lam1), float(lam2))
        if self._maps is None or self._maps[0] != key:
            first = self._map(self.with_second(lam2), self.first)
            with_first = self._map(self.config, self.first).config_at(lam1)
            self._maps = (key, (first, self._map(with_first, self.second)))
        return self._maps[1]

    def values(self, lam1: float, lam2: float) -> tuple[dict, dict]:
        """``({name: (value, d/dlam1)}, {name: (value, d/dlam2)})`` by the names of the
        transcription's vectors (:meth:`ParameterMap.values`)."""
        first, second = self.maps(lam1, lam2)
        return first.values(lam1), second.values(lam2)


__all__ = ["ParameterPair"]
