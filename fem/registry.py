"""Element type registry.

Element types are found through the entry-point group ``fem.elements``: each entry point's name
is the type name used in ``Model.element(type_name, ...)`` and its value the `ElementGroup`
subclass. The built-in types register through the same group (see ``pyproject.toml``), so a
third-party package adds a type by declaring, in its own ``pyproject.toml``::

    [project.entry-points."fem.elements"]
    my_spring = "my_package.spring:MySpring"

`register` adds a type at run time (for scripts and tests) without packaging.
"""

from __future__ import annotations

from importlib.metadata import entry_points

from fem.errors import ModelError

ENTRY_POINT_GROUP = "fem.elements"

_types: dict[str, type] = {}
_loaded = False


def _load_entry_points() -> None:
    global _loaded
    if _loaded:
        return
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _types:
            continue
        try:
            cls = ep.load()
        except Exception as exc:  # a broken plug-in must say which one it is
            raise ModelError(
                f"element type {ep.name!r}: cannot load entry point {ep.value!r}: {exc}"
            ) from exc
        _check_class(ep.name, cls)
        cls.type_name = ep.name
        _types[ep.name] = cls
    _loaded = True


def _check_class(name: str, cls) -> None:
    from fem.elements.base import ElementGroup

    if not (isinstance(cls, type) and issubclass(cls, ElementGroup)):
        raise ModelError(f"element type {name!r}: {cls!r} is not an ElementGroup subclass")


def register(name: str, cls: type) -> type:
    """Register `cls` as element type `name` (replacing any type of that name)."""
    _check_class(name, cls)
    cls.type_name = name
    _types[name] = cls
    return cls


def reload() -> None:
    """Forget the entry points read so far and read them again (after installing a plug-in)."""
    global _loaded
    _loaded = False
    _load_entry_points()


def get(name: str) -> type:
    """The `ElementGroup` subclass registered as `name`."""
    _load_entry_points()
    try:
        return _types[name]
    except KeyError:
        known = ", ".join(sorted(_types)) or "none"
        raise ModelError(f"unknown element type {name!r} (known types: {known})") from None


def names() -> list[str]:
    """Sorted names of every registered element type."""
    _load_entry_points()
    return sorted(_types)
