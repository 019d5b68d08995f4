"""latent-dmp: dynamic movement primitives in latent spaces (Bitzer & Vijayakumar 2009).

Fit a model to a few demonstrations, generate new movements from it, evaluate it, and read
and write motion capture, with the same numbers as the ``latent-dmp`` command.

Example::

    import latent_dmp
    demos, names = latent_dmp.read_amc("data/cmu/13.asf", "data/cmu/13_17.amc",
        [(2578, 2647), (348, 405), (3905, 3970)], frames=33)
    model = latent_dmp.fit(demos, seed=0)
    mid = model.generate(between=(0, 2), at=0.5)        # numpy (33, 59)
    model.write_bvh("mid.bvh", mid)
"""

from ._latent_dmp import (
    Demonstrations,
    Model,
    Stepper,
    __version__,
    fit,
    load,
    read_amc,
    read_bvh,
    read_csv,
    read_npy,
)

__all__ = [
    "CouplingMissError",
    "CouplingMissWarning",
    "Demonstrations",
    "Model",
    "Stepper",
    "TaskMissError",
    "TaskMissWarning",
    "__version__",
    "fit",
    "load",
    "read_amc",
    "read_bvh",
    "read_csv",
    "read_npy",
]


class TaskMissWarning(UserWarning):
    """A task request whose generated movement's measured task value misses the requested
    one by more than 1 cm (:meth:`Model.generate`; ``strict=True`` raises
    :class:`TaskMissError` instead). The message names both values."""


class TaskMissError(ValueError):
    """A strict task request (``Model.generate(..., strict=True)``) whose generated
    movement's measured task value misses the requested one by more than 1 cm; the message
    names both values."""


class CouplingMissWarning(TaskMissWarning):
    """A movement generated with obstacles (:meth:`Model.generate` with ``obstacles=`` or
    ``scene=``) that touches an obstacle, ends more than 1 cm from the uncoupled movement's
    end or misses its task value by more than 1 cm; ``strict=True`` raises
    :class:`CouplingMissError` instead. The message says which."""


class CouplingMissError(TaskMissError):
    """A strict request with obstacles whose coupled movement does not meet it (see
    :class:`CouplingMissWarning`)."""


def _model_from_json(text: str) -> Model:
    """Rebuild a pickled :class:`Model` from its model-file JSON."""
    return Model.from_json(text)
