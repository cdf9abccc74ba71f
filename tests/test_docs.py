"""The Sphinx documentation builds with warnings as errors, executing the notebooks (myst-nb), and its pages read right.

One build per session (the ``site`` fixture: it executes every notebook, minutes); the tests then open the
built HTML and check what a reader sees: tables rendered as tables, no machine paths, no warnings in cell
outputs, every tutorial's figures, the landing page's figure and verdict, the API's signatures and footer.
"""

import importlib.util
import json
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TUTORIALS = sorted(p.stem for p in (DOCS / "tutorials").glob("*.ipynb"))
# a Markdown pipe-table row or its header rule, as the raw text a reader would see
_PIPE_ROW = re.compile(r"^\s*\|.*\|.*\|\s*$|\|\s*:?-{3,}:?\s*\|", re.MULTILINE)
_MACHINE_PATH = re.compile(r"(?<![\w.~])(/work/|/home/|/tmp/|/root/)|site-packages")
_WARNING = re.compile(r"\b\w*Warning\b")
_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class _Page(HTMLParser):
    """A built page's visible text: all of it, the cell outputs, and what is not code; its images."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[tuple[str, bool, bool, bool]] = []  # (tag, hidden, in output, in code)
        self.text: list[str] = []
        self.outputs: list[str] = []
        self.prose: list[str] = []
        self.images: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        classes = (a.get("class") or "").split()
        hidden, output, code = self.stack[-1][1:] if self.stack else (False, False, False)
        hidden = hidden or tag in ("script", "style", "head", "template")
        output = output or "cell_output" in classes
        code = code or tag == "pre" or "cell_input" in classes
        if tag == "img":
            self.images.append(a.get("src") or "")
        if tag not in _VOID:
            self.stack.append((tag, hidden, output, code))

    def handle_endtag(self, tag):
        for i in range(len(self.stack) - 1, -1, -1):
            if self.stack[i][0] == tag:
                del self.stack[i:]
                break

    def handle_data(self, data):
        hidden, output, code = self.stack[-1][1:] if self.stack else (False, False, False)
        if hidden:
            return
        self.text.append(data)
        if output:
            self.outputs.append(data)
        if not code or output:
            self.prose.append(data)


def _read(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _flat(parts: list[str]) -> str:
    """Text with whitespace runs as one space and typographic quotes (docutils' smartquotes) as ASCII."""
    text = "".join(parts).translate(str.maketrans("‘’“”", "''\"\""))
    return re.sub(r"\s+", " ", text)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The built HTML folder (one Sphinx build for the module, notebooks executed, warnings as errors)."""
    pytest.importorskip("myst_nb")
    out = tmp_path_factory.mktemp("docs") / "html"
    # the notebooks' kernels import this checkout's package, as autodoc does (not another installed copy)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (str(ROOT), os.environ.get("PYTHONPATH"))))}
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q", str(DOCS), str(out)],
        capture_output=True,
        text=True,
        timeout=1800,
        cwd=ROOT,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def _pages(out: Path) -> list[Path]:
    pages = sorted(p for p in out.rglob("*.html") if "_static" not in p.parts and "_sources" not in p.parts)
    assert len(pages) > len(TUTORIALS), pages  # the tutorials, guides and API pages are all there
    return pages


@pytest.mark.slow
def test_sphinx_build_has_no_warnings(site):
    out = site  # built with -W: any warning fails the fixture
    assert (out / "api.html").exists()
    for name in TUTORIALS:
        assert (out / "tutorials" / f"{name}.html").exists(), name


@pytest.mark.slow
def test_no_page_shows_a_raw_markdown_table(site):
    out = site
    raw = {}
    for p in _pages(out):
        if m := _PIPE_ROW.search("".join(_read(p).prose)):
            raw[p.relative_to(out).as_posix()] = m.group(0)
    assert not raw, f"Markdown table pipes shown as text: {raw}"


@pytest.mark.slow
def test_no_page_shows_a_machine_path(site):
    out = site
    found = {}
    for p in _pages(out):
        text = "".join(_read(p).text)
        if m := _MACHINE_PATH.search(text):
            found[p.relative_to(out).as_posix()] = text[max(0, m.start() - 60) : m.end() + 60]
    assert not found, f"absolute paths in the rendered pages: {found}"


@pytest.mark.slow
def test_no_cell_output_carries_a_warning(site):
    out = site
    found = {}
    for name in TUTORIALS:
        outputs = "".join(_read(out / "tutorials" / f"{name}.html").outputs)
        if m := _WARNING.search(outputs):
            found[name] = outputs[max(0, m.start() - 120) : m.end() + 120]
    assert not found, f"warnings in cell outputs: {found}"


def _png_outputs(notebook: Path) -> int:
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    return sum("image/png" in o.get("data", {}) for c in cells for o in c.get("outputs", []))


@pytest.mark.slow
def test_every_tutorial_shows_its_figures(site):
    """Each executed notebook's PNG outputs are images of its page, and each image file is there."""
    out = site
    executed = out.parent / "jupyter_execute" / "tutorials"
    for name in TUTORIALS:
        page = _read(out / "tutorials" / f"{name}.html")
        images = [src for src in page.images if not src.startswith("data:")]
        expected = _png_outputs(executed / f"{name}.ipynb")
        assert len(images) >= expected, f"{name}: {len(images)} images on the page, {expected} PNG outputs"
        for src in images:
            file = (out / "tutorials" / src).resolve()
            assert file.is_file() and file.stat().st_size > 1000, f"{name}: image {src} missing or empty"
    assert sum(_png_outputs(executed / f"{n}.ipynb") for n in TUTORIALS) >= len(TUTORIALS)


def _bash_blocks(markdown: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", markdown, re.DOTALL)


def test_the_landing_page_gives_the_readmes_two_commands():
    readme = _bash_blocks((ROOT / "README.md").read_text(encoding="utf-8"))[:2]
    landing = _bash_blocks((DOCS / "index.md").read_text(encoding="utf-8"))[:2]
    assert len(readme) == 2 and landing == readme


@pytest.mark.slow
def test_the_landing_page_has_its_figure_commands_and_verdict(site):
    from adcs_toolbox.experiments.reproduce.summary import verdict_sentences

    out = site
    page = _read(out / "index.html")
    figures = [src for src in page.images if src.endswith("closed_loop.png")]
    assert figures and (out / figures[0]).is_file()
    text = _flat(page.text)
    for command in _bash_blocks((ROOT / "README.md").read_text(encoding="utf-8"))[:2]:
        assert command.strip() in text
    summary = json.loads((DOCS / "_data" / "verdict.json").read_text(encoding="utf-8"))
    sentences = verdict_sentences(summary)
    assert len(sentences) >= 5
    for sentence in sentences:
        assert _flat([sentence.replace("`", "")]) in text, sentence  # backticks: code, not text
    assert f"commit {summary['run']['commit']}" in text


@pytest.mark.slow
def test_the_footer_names_copyright_and_version(site):
    import adcs_toolbox

    out = site
    text = _flat(_read(out / "index.html").text)
    assert "© Copyright 2026, adcs_toolbox developers." in text
    assert "©. |" not in text
    assert adcs_toolbox.__version__ in text


@pytest.mark.slow
def test_the_api_is_one_page_per_package_with_readable_signatures(site):
    out = site
    for module in ("adcs_toolbox.core.attitude", "adcs_toolbox.sim", "adcs_toolbox.controllers", "adcs_toolbox.anfis"):
        assert (out / "api" / "generated" / f"{module}.html").is_file(), module
    api = _flat(_read(out / "api.html").text)
    assert "adcs_toolbox.experiments.reproduce.summary" in api
    pages = list((out / "api" / "generated").glob("*.html"))
    expanded = [p.name for p in pages if re.search(r"_NestedSequence|_SupportsArray|_Buffer", p.read_text("utf-8"))]
    assert not expanded, f"ArrayLike expanded into its union in {expanded}"
    attitude = _flat(_read(out / "api" / "generated" / "adcs_toolbox.core.attitude.html").text)
    assert re.search(r"euler321_to_quat\s*\(\s*angles\s*:\s*ArrayLike", attitude)


# a kernel's modules loaded, every warning recorded (not raised: tqdm.autonotebook catches what it raises)
_IN_A_KERNEL = (
    "import warnings; import ipykernel.zmqshell; w = warnings.catch_warnings(record=True); seen = w.__enter__(); "
    "warnings.simplefilter('always'); "
)


@pytest.mark.parametrize(
    ("module", "warns"),
    [("tqdm.auto", True), ("adcs_toolbox.core.progress", False)],
)
def test_progress_bars_import_quietly_in_a_kernel_without_ipywidgets(module, warns):
    """In a Jupyter kernel without ipywidgets, ``tqdm.auto`` warns at import (the docs showed it); ours does not."""
    pytest.importorskip("ipykernel")
    if importlib.util.find_spec("ipywidgets") is not None:
        pytest.skip("ipywidgets is installed: the widget bar draws")
    code = _IN_A_KERNEL + (
        f"import {module} as m; import tqdm.std; "
        "print(issubclass(m.tqdm, tqdm.std.tqdm), [str(x.message) for x in seen])"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    is_text_bar, messages = proc.stdout.strip().split(" ", 1)
    assert is_text_bar == "True"
    assert ("IProgress not found" in messages) is warns, messages
