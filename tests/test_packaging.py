"""Every package of the distribution ships ``py.typed``, so ``mypy --strict`` on a user's script sees its types."""

from __future__ import annotations

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_has_py_typed_and_ships_it() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    setuptools = project["tool"]["setuptools"]
    patterns = setuptools["packages"]["find"]["include"]
    top_level = sorted({p.rstrip("*") for p in patterns})
    assert top_level, "packages.find.include lists no package"
    package_data = setuptools["package-data"]
    for name in top_level:
        assert (ROOT / name / "__init__.py").is_file(), f"{name} is listed but is not a package"
        assert (ROOT / name / "py.typed").is_file(), f"{name}/py.typed is missing (PEP 561 marker)"
        assert "py.typed" in package_data.get(name, []), f"pyproject package-data does not ship {name}/py.typed"
