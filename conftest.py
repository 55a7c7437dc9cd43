"""Collection rules for the doctests of ``src/terrapath`` (pytest runs with ``--doctest-modules``).

Every module of the package is imported to collect its docstring examples, as ``terrapath.*``
(the editable install and pytest's rootdir-based import agree on the name, so nothing is imported
twice). The modules below must not be imported by collection.
"""

collect_ignore = [
    # Runs code at import: the forkserver of the local sweep pool imports it to load every kernel
    # (tens of seconds) before forking workers; it has no docstring examples.
    "src/terrapath/experiments/_preload.py",
]
