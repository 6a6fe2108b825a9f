"""Resolve Python cross-references to names re-exported by a package.

``sandspin.params.RunParams`` is defined in ``sandspin.params.runs``, which is where the
API reference documents it (each object once, on its defining module's page). A reference
written as ``:class:`sandspin.params.RunParams``` or, inside ``sandspin.params.runs``, as
``:class:`ModelOptions``` would find no target; on Sphinx's ``missing-reference`` event this
extension imports the object the name means and retries with the name of its definition,
``obj.__module__ + "." + obj.__qualname__``. Names that import nothing stay unresolved.
"""

import importlib


def _lookup(name):
    """The object that dotted ``name`` means, or None: the longest importable module, then attributes."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:  # noqa: BLE001 - any failure to import means "not this prefix"
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _defined_as(obj, name):
    """Where ``obj`` (found as ``name``) is defined: a class or function's own path, or a member's under it."""
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if isinstance(module, str) and isinstance(qualname, str) and "<" not in qualname:
        return f"{module}.{qualname}"
    owner, _, member = name.rpartition(".")  # a property or attribute: its owner's definition, then the name
    found = _lookup(owner) if owner else None
    if found is not None and found is not obj:
        base = _defined_as(found, owner)
        if base:
            return f"{base}.{member}"
    return None


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget") or ""
    module, cls = node.get("py:module") or "", node.get("py:class") or ""
    if not (target.startswith("sandspin") or module.startswith("sandspin")):
        return None
    candidates = [f"{module}.{cls}.{target}"] if module and cls else []
    candidates += [f"{module}.{target}"] if module else []
    candidates.append(target)
    domain = env.get_domain("py")
    for name in dict.fromkeys(candidates):
        obj = _lookup(name)
        if obj is None:
            continue
        real = _defined_as(obj, name)
        if real and real != target:
            found = domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], real, node, contnode)
            if found is not None:
                return found
            found = domain.resolve_any_xref(env, node["refdoc"], app.builder, real, node, contnode)
            if found:
                return found[0][1]
    return None


def setup(app):
    app.connect("missing-reference", _missing_reference)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
