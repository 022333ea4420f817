"""The one segment judge of :mod:`nogo.geometry`, compiled (numba, the optional ``rl`` extra): its elementwise
arithmetic on floats, a segment at a time (:func:`first_segment_events`), for one path in microseconds where
numpy's per-call overhead costs hundreds (a rollout of an agent judges a few dozen segments).

Nothing is written twice: the functions compiled are :mod:`nogo.geometry`'s own, with ``select`` (np.where
there) given its scalar meaning here. numba caches the result on disc keyed on ``geometry.py``, where every
compiled function lives. :func:`nogo.result.segment_events` uses it wherever a process has imported this
module (the agents' rollouts do), numpy's form elsewhere; a test holds the two to the same answers, bit for
bit.
"""

from __future__ import annotations

import numba
from numba import types
from numba.extending import overload, register_jitable

from nogo import geometry


@overload(geometry.select)
def _select(cond, a, b):
    if isinstance(cond, types.Boolean):
        return lambda cond, a, b: a if cond else b
    return None


for _f in (geometry.disc_entry_t, geometry.leaves_t, geometry.bounds_exit_t, geometry.first_event):
    register_jitable(error_model="numpy")(_f)

first_segment_events = numba.njit(cache=True, nogil=True, error_model="numpy")(geometry.first_segment_events_each)
""":func:`nogo.geometry.first_segment_events_each`, compiled."""

segments_clear_each = numba.njit(cache=True, nogil=True, error_model="numpy")(geometry.segments_clear_each)
""":func:`nogo.geometry.segments_clear_each`, compiled."""
