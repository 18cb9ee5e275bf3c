"""Save and restore the evolving state of a time-stepped model (one implementation for every model)."""

from __future__ import annotations

import math

__all__ = ["Stateful"]


class Stateful:
    """Mixin: ``get_state``/``set_state`` over the attribute names in ``STATE``.

    ``FINITE`` names the float attributes that must be finite for the model to step;
    :meth:`check_state` raises on any other value (a corrupt or hand-made restored state).
    """

    STATE: tuple[str, ...] = ()
    FINITE: tuple[str, ...] = ()

    def get_state(self) -> dict:
        """All the state that evolves, as a dict of plain floats, bools and tuples."""
        return {k: getattr(self, k) for k in self.STATE}

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state` (a serialised state's lists become tuples).

        Raises
        ------
        KeyError
            Naming the first missing entry; nothing is changed then.
        """
        missing = [k for k in self.STATE if k not in state]
        if missing:
            raise KeyError(f"state lacks {missing[0]!r}")
        for k in self.STATE:
            value = state[k]
            setattr(self, k, tuple(value) if isinstance(value, list) else value)

    def check_state(self) -> None:
        """Raise ``ValueError`` naming the first entry of ``FINITE`` that is not a finite number."""
        for k in self.FINITE:
            value = getattr(self, k)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"state {k} = {value!r}: not a finite number (a corrupt restored state)")
