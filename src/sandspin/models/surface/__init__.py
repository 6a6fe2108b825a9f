"""The whole surface, ``h(x, y)``: its grid (:mod:`.grid`), its model (:mod:`.model`) and its rules (:mod:`.rules`).

Each rule is one folder: :mod:`.projection` (the default) and :mod:`.bondclip`. Importing this package does
not import a rule's kernels: a rule's stepping module is imported when a run uses it.
"""
