"""The page's files are package data: a wheel built from the source tree carries every one of them."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
PACKAGES = ("kb", "ingest", "reasoning", "queries", "vimantic", "ontologies")


def test_a_built_wheel_holds_every_file_of_the_page(tmp_path: Path) -> None:
    # Built from a copy, so that the build leaves nothing (build/, *.egg-info) in the shared tree.
    source = tmp_path / "source"
    source.mkdir()
    shutil.copy(ROOT / "pyproject.toml", source)
    readme = ROOT / "README.md"
    (source / "README.md").write_text(readme.read_text(encoding="utf-8") if readme.exists() else "vimantic\n", encoding="utf-8")
    for package in PACKAGES:
        shutil.copytree(ROOT / package, source / package, ignore=shutil.ignore_patterns("__pycache__"))
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--wheel-dir", str(tmp_path / "dist"), str(source)],
        capture_output=True, text=True, timeout=240,
    )
    assert built.returncode == 0, built.stderr
    (wheel,) = (tmp_path / "dist").glob("vimantic-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    page = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "vimantic" / "web").rglob("*") if p.is_file())
    assert "vimantic/web/index.html" in page
    assert [p for p in page if p not in names] == []
    assert "vimantic/api/web.py" in names
