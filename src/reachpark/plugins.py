"""Plugins: modules and files that register controllers, planners, estimators or
disturbance profiles of one's own.

A plugin is any Python module (``"my_package.controllers"``) or file
(``"my_controller.py"``) that registers entries when it is imported, for example with
:func:`reachpark.control.registry.register_controller`. It is named

* in a scenario or study file: ``plugins = ["my_controller.py"]`` (a relative file
  path is resolved against the file's directory);
* on the command line: ``reachpark --plugin my_controller.py simulate ...`` (before or
  after the subcommand; repeatable);
* from Python: :func:`load_plugins`.

A scenario records the plugins it was loaded with (:attr:`reachpark.Scenario.plugins`,
files as absolute paths) and :func:`reachpark.simulate` loads them first, so that the
worker processes of a sweep or a tuning study, which start from a fresh interpreter,
know the entries too. Loading is idempotent: a plugin runs once per process.

Installed packages can instead declare entry points (:mod:`reachpark.registry`);
those need no ``plugins`` key at all.

Examples
--------
>>> load_plugins(["json"])  # any importable module (a plugin without registrations)
('json',)
>>> load_plugins(["no_such_module_here"])
Traceback (most recent call last):
...
reachpark.errors.PluginError: plugins: 'no_such_module_here': cannot import it ...
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import logging
import sys
from collections.abc import Iterable
from pathlib import Path

from reachpark.errors import PluginError

__all__ = ["load_plugins", "loaded_plugins", "resolve_plugin"]

log = logging.getLogger(__name__)

#: Plugins imported in this process (normalised spec -> module name), in load order.
_LOADED: dict[str, str] = {}


def _is_file(spec: str) -> bool:
    return spec.endswith(".py") or "/" in spec or "\\" in spec


def resolve_plugin(spec: str, base_dir: str | Path | None = None) -> str:
    """The normalised form of a plugin spec: a file as an absolute path (relative ones
    resolved against ``base_dir``, default the working directory), a module name as
    it is.

    Raises
    ------
    PluginError
        ``spec`` is not a non-empty string, or names a file that does not exist.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise PluginError(f"plugins: {spec!r}: expected a module name or a .py file path")
    if not _is_file(spec):
        return spec
    path = Path(spec).expanduser()
    if not path.is_absolute():
        path = Path(base_dir or ".") / path
    path = path.resolve()
    if not path.is_file():
        raise PluginError(f"plugins: {spec!r}: no such file ({path})")
    return str(path)


def _module_name(path: str) -> str:
    """A stable module name for a plugin file (the same in every process)."""
    digest = hashlib.sha256(path.encode()).hexdigest()[:10]
    stem = "".join(c if c.isalnum() else "_" for c in Path(path).stem)
    return f"reachpark_plugin_{stem}_{digest}"


def _import(spec: str) -> str:
    if not _is_file(spec):
        try:
            importlib.import_module(spec)
        except ImportError as exc:
            raise PluginError(
                f"plugins: {spec!r}: cannot import it ({type(exc).__name__}: {exc})"
            ) from None
        return spec
    name = _module_name(spec)
    loader_spec = importlib.util.spec_from_file_location(name, spec)
    if loader_spec is None or loader_spec.loader is None:
        raise PluginError(f"plugins: {spec!r}: not a Python file")
    module = importlib.util.module_from_spec(loader_spec)
    sys.modules[name] = module  # classes defined in it pickle by this name
    try:
        loader_spec.loader.exec_module(module)
    except Exception as exc:  # the user's code: report it as bad input, with its cause
        del sys.modules[name]
        raise PluginError(f"plugins: {spec!r}: failed ({type(exc).__name__}: {exc})") from exc
    return name


def load_plugins(specs: Iterable[str], base_dir: str | Path | None = None) -> tuple[str, ...]:
    """Import the plugins ``specs`` (each once per process).

    Parameters
    ----------
    specs : iterable of str
        Module names or ``.py`` file paths.
    base_dir : path, optional
        Directory relative file paths are resolved against (default: the working
        directory).

    Returns
    -------
    tuple of str
        The normalised specs (:func:`resolve_plugin`), for recording in a scenario.

    Raises
    ------
    PluginError
        A spec cannot be resolved or imported; the message names it and the cause.
    """
    if isinstance(specs, str):
        specs = [specs]
    out: list[str] = []
    for spec in specs:
        norm = resolve_plugin(spec, base_dir)
        if norm not in _LOADED:
            _LOADED[norm] = _import(norm)
            log.info("loaded plugin %s", norm)
        if norm not in out:
            out.append(norm)
    return tuple(out)


def loaded_plugins() -> tuple[str, ...]:
    """The plugins loaded in this process so far (normalised specs, in load order)."""
    return tuple(_LOADED)
