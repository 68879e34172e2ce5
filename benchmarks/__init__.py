"""The benchmark scripts (a package, not installed with kdtransfer).

Run each from the repository root as a module, e.g. ``python -m benchmarks.controller_tick``
(``python -m benchmarks.run_all`` runs the quick version of all of them); they import their
shared helpers as ``benchmarks.common`` and the library as ``kdtransfer``, never ``tests/``.
The smoke tests import them the same way (pytest puts the repository root on ``sys.path``).
"""
