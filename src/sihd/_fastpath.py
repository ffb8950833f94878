"""The one-sample path of :meth:`sihd.base.Differentiator.step`.

For a one-channel stream without timestamps, ``step()`` runs the method's
step as one specialized Python function on Python floats (the state lives
in that function's closure while it is armed) instead of going through
:meth:`~sihd.base.Differentiator.process`; any other call that reads the
state puts it back in the state array first.

A mixin of :class:`~sihd.base.Differentiator`, not module functions: these
are methods of the object that read and set its stream's state, the kernel
schemes override :meth:`FastPath._specialized_step`, and ``step()`` arms
the path on the object itself. The mixin holds no attributes of its own
and no constructor: ``_fast``, ``_live`` and ``_state_array`` are set by
the constructor and the state access of :mod:`sihd.base`.
"""

from __future__ import annotations

import numpy as np


class FastPath:
    """The one-sample path of ``step()``: arming, disarming, its hook and its two exits."""

    def _arm(self) -> bool:
        """Start the one-sample path of :meth:`step` if this stream allows it.

        It needs a started one-channel stream without timestamps whose last
        step had the nominal period, and a method with a plain-Python step.
        Any other call reading the state (``process``, ``state``...) puts the
        state back in the array and disarms it.
        """
        st = self._state_array
        if (st is None or st.shape[0] != 1 or self._t_last == self._t_last or self._h_last != self.h
                or self._fit_buf is not None or self.band is not None):
            # with a band every sample counts as the last one sent, which process() keeps
            return False
        got = self._python_step()
        if got is None:
            return False
        width = got[2]
        state = tuple(float(v) for v in st[0, :width])
        path = self._specialized_step(state, self._step_fallback, self._step_general)
        if path is None:
            return False
        self._fast, self._live = path
        # an attribute of the instance: ``d.step(y)`` is then one Python call
        self.__dict__["step"] = self._fast
        return True

    def _disarm(self) -> None:
        """Put the state of an armed path back in the state array and stop the path."""
        live = self._live
        if live is not None:
            self._live = None
            self._fast = None
            self.__dict__.pop("step", None)
            self._state_array[0, : len(live())] = live()

    def _specialized_step(self, state: tuple, fallback, general):
        """``(step, state getter)``: the one-sample path as one function, or None.

        ``step(y, t=None)`` must compute exactly what :meth:`_python_step`'s
        function does, send a non-finite sample or result (or an arithmetic
        exception) to ``fallback(y)`` and any other call to ``general(y, t)``.
        """
        return None

    def _step_general(self, y, t):
        """A call the one-sample path does not take (timestamps, arrays, numpy scalars)."""
        self._disarm()
        return type(self).step(self, y, t)

    def __getstate__(self):
        # the one-sample path is a closure over this object: a copy (copy, pickle)
        # takes the state out of it and arms its own path on its first step()
        self._disarm()
        st = dict(self.__dict__)
        st["_fast"] = st["_live"] = None
        st.pop("step", None)
        return st

    def _step_fallback(self, y: float):
        """The general path for one sample the one-sample path does not take
        (NaN, infinity, overflow, or arithmetic Python refuses where the
        kernel gives the IEEE result): through :meth:`process`."""
        self._disarm()
        est = self.process(np.array([y]))
        return tuple(float(v) for v in est.x[0])

