"""A Pinocchio data per thread: the scratch space of a model shared by threads that compute at once."""

from __future__ import annotations

import threading

import pinocchio as pin

__all__ = ["thread_data"]


def thread_data(scratch: threading.local, model: pin.Model) -> pin.Data:
    """This thread's data of ``model``, kept in ``scratch`` (made on a thread's first call).

    One data shared between threads gave each thread the other's results: the app designs in its worker while
    a callback checks a typed value's reach and the simulation runs (a design 0.44 rad off in a test).
    """
    data: pin.Data | None = getattr(scratch, "data", None)
    if data is None:
        data = scratch.data = model.createData()
    return data
