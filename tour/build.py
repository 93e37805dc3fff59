"""Executes the tour (tour/NN_*.py, jupytext percent format) and renders each notebook to HTML.

    python tour/build.py                 # every notebook, into tour/_build/ (.ipynb and .html)
    python tour/build.py 01_lucy_twin    # only those whose name starts with one of the arguments

Each notebook runs in a fresh kernel of this Python (which must have the `isomorph` package,
numpy, matplotlib, ipykernel, jupytext, nbclient and nbconvert: the validation venv after
python/install.sh). Its working directory is tour/_build/NAME/, so files it writes stay out
of the source tree. A cell that raises (the last cell of each notebook asserts its headline
numbers) fails the build: the script exits 1 after rendering whatever did run, with the
error in the HTML.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError
from nbconvert import HTMLExporter

HERE = Path(__file__).resolve().parent
OUT = HERE / "_build"


def build(source: Path) -> bool:
    name = source.stem
    work = OUT / name
    work.mkdir(parents=True, exist_ok=True)
    notebook = jupytext.read(source)
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    client = NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(work)}})
    started = time.perf_counter()
    ok = True
    try:
        client.execute()
    except CellExecutionError as e:
        ok = False
        print(f"tour: {name} FAILED\n{e}", file=sys.stderr)
    seconds = time.perf_counter() - started
    nbformat.write(notebook, OUT / f"{name}.ipynb")
    html, _ = HTMLExporter().from_notebook_node(notebook)
    (OUT / f"{name}.html").write_text(html, encoding="utf-8")
    print(f"tour: {name} {'ok' if ok else 'FAILED'} in {seconds:.1f} s -> {OUT / (name + '.html')}", file=sys.stderr)
    return ok


def main(prefixes: list[str]) -> int:
    sources = sorted(p for p in HERE.glob("[0-9][0-9]_*.py"))
    if prefixes:
        sources = [p for p in sources if any(p.stem.startswith(x) for x in prefixes)]
    if not sources:
        print(f"tour: no notebook matches {prefixes}", file=sys.stderr)
        return 1
    failed = [p.stem for p in sources if not build(p)]
    if failed:
        print(f"tour: {len(failed)} notebook(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
