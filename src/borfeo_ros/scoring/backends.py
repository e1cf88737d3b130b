"""The factory that builds a scoring backend by name (the interface: backend_base)."""

from borfeo_ros.scoring.backend_base import (  # noqa: F401  (re-exported: the package's names)
    Backend,
    BackendUnavailable,
    MissingDependency,
    ModelUnavailable,
)


def _make_minixception(**options):
    from borfeo_ros.scoring.minixception import MiniXceptionBackend
    return MiniXceptionBackend(**options)


def _make_pyfeat(**options):
    from borfeo_ros.scoring.pyfeat_backend import PyFeatBackend
    return PyFeatBackend(**options)


_FACTORIES = {
    "minixception": _make_minixception,
    "pyfeat": _make_pyfeat,
}
BACKEND_NAMES = tuple(_FACTORIES)
DEFAULT_BACKEND = "minixception"


def make_backend(name: str = DEFAULT_BACKEND, **options) -> Backend:
    """Build the backend called ``name`` ("minixception", the default, or "pyfeat").

    Options go to the backend's constructor (see docs/scorer.md). An unknown
    name raises ValueError listing the known ones; a backend that cannot run
    here raises BackendUnavailable (ModelUnavailable / MissingDependency).
    """
    key = (name or DEFAULT_BACKEND).strip().lower() if isinstance(name, str) else name
    if key not in _FACTORIES:
        raise ValueError("unknown scoring backend %r; available: %s" % (name, ", ".join(BACKEND_NAMES)))
    return _FACTORIES[key](**options)
