"""The progress bar class: tqdm's notebook widget where it can draw, tqdm's text bar everywhere else.

``tqdm.auto`` picks the widget in any Jupyter kernel and, when ipywidgets is not installed,
warns at import and falls back to the text bar; here the widget is picked only when it can
draw, so nothing warns.
"""

from __future__ import annotations

import sys

from tqdm import std

__all__ = ["tqdm"]


def _progress_class() -> type[std.tqdm]:
    """``tqdm.notebook.tqdm`` in a Jupyter kernel with ipywidgets, ``tqdm.std.tqdm`` otherwise."""
    if "ipykernel.zmqshell" in sys.modules:  # a Jupyter kernel (notebook, lab, VS Code)
        from tqdm import notebook

        if getattr(notebook, "IProgress", None) is not None:  # ipywidgets is installed: the widget can draw
            return notebook.tqdm
    return std.tqdm


tqdm = _progress_class()
