"""Element type registry.

Element types are found through the entry-point group ``fem.elements``: each entry point's name
is the type name used in ``Model.element(type_name, ...)`` and its value the `ElementGroup`
subclass. The built-in types register through the same group (see ``pyproject.toml``), so a
third-party package adds a type by declaring, in its own ``pyproject.toml``::

    [project.entry-points."fem.elements"]
    my_spring = "my_package.spring:MySpring"

Entry points are imported one by one, when their type is first asked for: a plug-in that fails
to import is reported (a warning) and raises `ModelError` only when its own type is used; every
other type keeps working. `register` adds a type at run time (for scripts and tests) without
packaging. The type name belongs to the group made by `create`, not to the class, so one class
may be registered under several names.
"""

from __future__ import annotations

import logging
import warnings
from importlib.metadata import entry_points

from fem.errors import ModelError

ENTRY_POINT_GROUP = "fem.elements"

log = logging.getLogger(__name__)

_types: dict[str, type] = {}  # loaded or registered types
_broken: dict[str, str] = {}  # type name -> why its entry point cannot be loaded
_declared: dict | None = None  # type name -> entry point (read once, not imported)


def _entry_points() -> dict:
    global _declared
    if _declared is None:
        _declared = {}
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            _declared.setdefault(ep.name, ep)  # the first distribution on sys.path wins
    return _declared


def _load(name: str) -> None:
    ep = _entry_points().get(name)
    if ep is None or name in _broken:
        return
    try:
        cls = ep.load()
        _check_class(name, cls)
    except Exception as exc:  # a broken plug-in must say which one it is, and break no other
        _broken[name] = f"element type {name!r}: cannot load entry point {ep.value!r}: {exc}"
        log.warning("%s", _broken[name])
        warnings.warn(_broken[name], RuntimeWarning, stacklevel=3)
        return
    _types[name] = cls


def _check_class(name: str, cls) -> None:
    from fem.elements.base import ElementGroup

    if not (isinstance(cls, type) and issubclass(cls, ElementGroup)):
        raise ModelError(f"element type {name!r}: {cls!r} is not an ElementGroup subclass")
    if not cls.linear and cls.initial_stiffness is ElementGroup.initial_stiffness:
        raise ModelError(f"element type {name!r}: {cls.__name__} is nonlinear (linear = False) "
                         "and must define initial_stiffness()")


def register(name: str, cls: type) -> type:
    """Register `cls` as element type `name` (replacing any type of that name)."""
    _check_class(name, cls)
    _types[name] = cls
    _broken.pop(name, None)
    return cls


def reload() -> None:
    """Forget the entry points read so far (after installing a plug-in); types added with
    `register` are kept, unless an entry point of the same name replaces them."""
    global _declared
    _declared = None
    _broken.clear()
    for name in _entry_points():
        _types.pop(name, None)


def get(name: str) -> type:
    """The `ElementGroup` subclass registered as `name` (its entry point imported now if it
    was not yet)."""
    if name not in _types:
        _load(name)
    try:
        return _types[name]
    except KeyError:
        if name in _broken:
            raise ModelError(_broken[name]) from None
        known = ", ".join(names()) or "none"
        raise ModelError(f"unknown element type {name!r} (known types: {known})") from None


def create(name: str, tags, params: list[dict], ndm: int, ndf: int, cls: type | None = None):
    """A group of element type `name` (of class `cls`, default the registered one) with
    ``type_name = name`` set before ``__init__`` runs, so the constructor can name it."""
    cls = get(name) if cls is None else cls
    group = cls.__new__(cls)
    group.type_name = name
    group.__init__(tags, params, ndm, ndf)
    return group


def names() -> list[str]:
    """Sorted names of every declared or registered element type (nothing is imported)."""
    return sorted(set(_entry_points()) | set(_types))


def available() -> list[str]:
    """Sorted names of the element types that load (each entry point imported; a broken one
    is warned about and left out)."""
    for name in _entry_points():
        if name not in _types:
            _load(name)
    return sorted(_types)


def broken() -> dict[str, str]:
    """Entry points that failed to load so far: type name -> the reason."""
    return dict(_broken)
