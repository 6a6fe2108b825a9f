"""The whole surface, ``h(x, y)``: its grid, its model and its rules (``grid``, ``model`` and ``rules`` here).

Each rule is one folder: :mod:`sandspin.models.surface.projection` (the default) and
:mod:`sandspin.models.surface.bondclip`. Importing this package does
not import a rule's kernels: a rule's stepping module is imported when a run uses it.
"""
