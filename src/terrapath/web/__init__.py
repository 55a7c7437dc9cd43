"""``terrapath serve``: a live web view of planning and driving, and an HTTP planning API.

An optional extra: ``pip install "terrapath[web]"`` (FastAPI, uvicorn, websockets). The page is
one static HTML file with plain JavaScript and CSS (no build step, nothing fetched from outside
the machine); the server plans with ``tp.plan`` / ``compare_methods`` and streams a live drive
(:mod:`.live`, ``tp.drive``'s simulator stepped at real time x a speed-up) over a WebSocket.

The package sits at the CLI's level of the layers: it may import every other package.
Importing it imports no web framework; :func:`create_app` and :func:`serve` do, and raise
:class:`ImportError` naming the extra when it is missing (:func:`require_extra`).
"""

from __future__ import annotations

import importlib.util
from typing import Any

__all__ = ["MISSING_EXTRA", "create_app", "require_extra", "serve"]

#: The one line shown when the web extra is missing.
MISSING_EXTRA = (
    'terrapath serve needs the web extra: pip install "terrapath[web]" '
    "(FastAPI, uvicorn and websockets); missing: {missing}"
)

_NEEDED = ("fastapi", "uvicorn", "websockets")


def require_extra() -> None:
    """Raise :class:`ImportError` with :data:`MISSING_EXTRA` if a package of the extra is
    missing."""
    missing = [m for m in _NEEDED if importlib.util.find_spec(m) is None]
    if missing:
        raise ImportError(MISSING_EXTRA.format(missing=", ".join(missing)))


def create_app(*args: Any, **kwargs: Any) -> Any:
    """See :func:`terrapath.web.app.create_app`."""
    require_extra()
    from .app import create_app as _create

    return _create(*args, **kwargs)


def serve(*args: Any, **kwargs: Any) -> None:
    """See :func:`terrapath.web.app.serve`."""
    require_extra()
    from .app import serve as _serve

    _serve(*args, **kwargs)
