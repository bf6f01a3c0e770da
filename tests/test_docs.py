"""The repository explains itself: no citation of developer-only notes, no dead links, and the
README's comparison figures are the committed results."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from forceloco.eval import claims

ROOT = Path(__file__).resolve().parent.parent
# spelled out at run time so that this file does not match itself
NOTES = "spec".upper()
FORBIDDEN = (f"{NOTES} §", f"{NOTES}.md")
#: [text](target) links, images included; the target ends at whitespace or ")"
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")


def repository_files() -> list[Path]:
    """Tracked files plus new ones not yet committed (untracked and not ignored)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return sorted({ROOT / name for name in out.split("\0") if name and (ROOT / name).is_file()})


def prose(path: Path) -> list[str]:
    """The lines of a markdown file outside fenced code blocks."""
    lines, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced:
            lines.append(line)
    return lines


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for line in prose(path):
        if match := HEADING.match(line):
            slug = anchor(match.group(1))
            out.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
            seen[slug] = seen.get(slug, 0) + 1
    return out


def documents() -> list[Path]:
    docs = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]
    return [*docs, *sorted((ROOT / "checkpoints").glob("*/TRAINING.md"))]


def test_no_file_cites_developer_notes():
    hits = []
    for path in repository_files():
        if path.suffix not in (".py", ".md"):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if any(marker in line for marker in FORBIDDEN):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not hits, "cite the paper or docs/design.md instead:\n" + "\n".join(hits)


@pytest.mark.parametrize("doc", documents(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc: Path):
    broken = []
    for line in prose(doc):
        for target in LINK.findall(line):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):
                continue  # http:, https:, mailto: ...
            path_part, _, fragment = target.partition("#")
            dest = (doc.parent / path_part).resolve() if path_part else doc
            if not dest.exists():
                broken.append(f"{target}: no such file")
            elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
                broken.append(f"{target}: no heading #{fragment} in {dest.relative_to(ROOT)}")
    assert not broken, f"broken links in {doc.relative_to(ROOT)}:\n" + "\n".join(broken)


def readme_figures() -> str:
    """The README's text without bold markers, as its figures are compared to results."""
    return (ROOT / "README.md").read_text(encoding="utf-8").replace("**", "")


def test_readme_comparison_figures_match_the_committed_results():
    """The README's comparison table and claim count are copied by hand from
    docs/results/comparison/summary.json: a rerun of the evaluation must be copied over."""
    summary = json.loads((ROOT / "docs/results/comparison/summary.json").read_text())
    readme = readme_figures()
    holds = sum(c["verdict"] == claims.HOLDS for c in summary["claims"])
    assert f"{holds} of the paper's {len(summary['claims'])} claims hold" in readme
    for variant, figures in summary["variants"].items():
        assert f"{figures['E_vel']:.3f} / {figures['E_ori']:.3f}" in readme, variant
        rates = figures["survival"]
        cases = " / ".join(f"{100 * rates[c]:.1f}" for c in ("x", "y", "z"))
        mean = f"{100 * rates['mean']:.1f} %"
        assert f"{cases} % (mean {mean})" in readme or f"{cases} % ({mean})" in readme, (variant, cases)


def test_readme_check_table_matches_the_shipped_acceptance():
    """The README's `forceloco check` rows are copied by hand from
    checkpoints/ours/acceptance/check.json (scripts/acceptance.sh): a reshipped Ours must have
    them copied over."""
    result = json.loads((ROOT / "checkpoints/ours/acceptance/check.json").read_text())
    readme = readme_figures()
    walking = result["walking"]
    still = walking["e_vel_standing_still"]
    assert f"| {walking['e_vel']:.3f} (a robot standing still: {still:.3f})" in readme
    assert f"| falls in 64 robots × 30 s | {walking['falls']}" in readme
    rmse = result["force"]["force_rmse_n"]
    assert f"| {' / '.join(f'{rmse[c]:.2f}' for c in ('+x', '-x', '+y', '-y', '+z', '-z'))} N |" in readme


def test_readme_time_to_walk_figures_match_the_committed_benchmark():
    """The README's training-speed figures (E_vel after N minutes) are copied by hand from
    benchmarks/results/time_to_walk.json: a new measurement must have them copied over."""
    rows = json.loads((ROOT / "benchmarks/results/time_to_walk.json").read_text())["rows"]
    by_minute = {round(r["minutes"]): r["E_vel"] for r in rows}
    line = next(ln for ln in readme_figures().splitlines(keepends=True) if "time to walk" in ln)
    text = line + readme_figures().split(line, 1)[1].split("\n\n", 1)[0]
    cited = re.findall(r"(\d\.\d{3}) after (\d+)", text)
    assert cited, "no 'E_vel after N minutes' figures in the README's training-speed paragraph"
    for e_vel, minutes in cited:
        assert f"{by_minute[int(minutes)]:.3f}" == e_vel, minutes
