"""The ``verdict`` directive: the verdict on the paper, as sentences built at build time from a committed summary.

``docs/_data/verdict.json`` is :func:`adcs_toolbox.experiments.reproduce.summary.verdict_summary` of a named
run; the directive renders :func:`~adcs_toolbox.experiments.reproduce.summary.verdict_sentences` of it as a
bullet list (rebuilt when the JSON changes), the sentences' backticked commands as code. Regenerate the JSON
from a run's folder with
``python -m adcs_toolbox.experiments.reproduce.summary OUT_DIR docs/_data/verdict.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective

from adcs_toolbox.experiments.reproduce.summary import verdict_sentences

SUMMARY = Path("_data") / "verdict.json"  # relative to the docs' source folder


class VerdictDirective(SphinxDirective):
    """``.. verdict::``: one bullet per sentence of the committed summary."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        path = Path(self.env.srcdir) / SUMMARY
        self.env.note_dependency(str(path))
        sentences = verdict_sentences(json.loads(path.read_text(encoding="utf-8")))
        items = nodes.bullet_list(classes=["verdict"])
        for sentence in sentences:
            paragraph = nodes.paragraph()
            for i, part in enumerate(sentence.split("`")):  # `command` as code, kept from smart quotes and dashes
                if part:
                    paragraph += nodes.literal(part, part) if i % 2 else nodes.Text(part)
            items += nodes.list_item("", paragraph)
        return [items]


def setup(app: Sphinx) -> dict:
    app.add_directive("verdict", VerdictDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
