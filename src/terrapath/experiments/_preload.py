"""Imported once by the forkserver of the local pool: loads terrapath and every kernel, so that
each worker forked from it starts warm (no re-import, no kernel loading per worker or per run)."""

from __future__ import annotations

from ..search.registry import available_methods
from .runner import warm_worker

warm_worker(available_methods(), drive=True)
