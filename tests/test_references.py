"""Every reference in the repository is one its reader has: no path of one machine, no notes that
live outside the repository. Facts are stated where they are used and cite their public source
(the PX4, MAVSDK, pymavlink, MAVProxy or QGroundControl file), papers by file name and section.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
THIS = Path(__file__).resolve().relative_to(ROOT).as_posix()
# The shared folder beside the repository (its reference notes, its house-style file): a user
# of the project does not have it.
OUTSIDE = ("/shared/", "shared/reference", "STYLE.md", "../shared")


def _tracked_lines_naming(*needles: str) -> list[str]:
    """`git grep` over the tracked files (this one excepted): the lines naming any needle."""
    args = ["git", "-C", str(ROOT), "grep", "-n", "-I", "-F"]
    for needle in needles:
        args += ["-e", needle]
    out = subprocess.run([*args, "--", ".", f":!{THIS}"], capture_output=True, text=True)
    assert out.returncode in (0, 1), out.stderr   # 1: no match; anything else is an error
    return out.stdout.splitlines()


def test_the_search_sees_the_tracked_files():
    """The rule below would pass vacuously if git grep saw nothing: prove it finds a line."""
    assert any(line.startswith("README.md:") for line in _tracked_lines_naming("gcs demo"))


def test_no_tracked_file_points_outside_the_repository():
    assert _tracked_lines_naming(*OUTSIDE) == []
