"""Build glide's documentation: ``make docs`` runs ``python docs/build.py`` (into docs/_build/html).

    python docs/build.py [SPHINX-BUILD OPTIONS]

Runs ``sphinx-build -W --keep-going -b html docs docs/_build/html`` in this process: warnings are errors,
broken cross-references too (nitpicky), and a gallery script that fails fails the build. Sphinx and
sphinx-gallery rebuild only what changed in docs/; when glide's own code, data or templates changed since
the last build (a hash of them is kept in docs/_build/glide-source.sha256), everything is rebuilt and every
gallery script runs again, so that the API pages and the figures are never those of older code.

The process ends with :func:`glidecore.fmu.process_exit.exit_process`: the gallery runs FMUs, and a process
that has loaded a Python-based FMU's binary can abort at exit (pythonfmu's teardown bug,
glidecore/fmu/process_exit.py). Extra arguments go to sphinx-build (``-E`` rereads every page;
``-D plot_gallery=0`` skips running the gallery). ``GLIDE_DOCS_JOBS=1`` runs the gallery scripts in this
process instead of two worker processes.
"""

import hashlib
import sys
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
OUT = DOCS / "_build" / "html"
STAMP = DOCS / "_build" / "glide-source.sha256"


def source_hash() -> str:
    """SHA-256 of everything the pages are computed from besides docs/: glidecore (code and data), the
    report templates and the FMU sources."""
    h = hashlib.sha256()
    for folder in ("glidecore", "templates", "fmu_src"):
        for p in sorted((REPO / folder).rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".fmu"):
                h.update(str(p.relative_to(REPO)).encode())
                h.update(p.read_bytes())
    return h.hexdigest()


def main(argv=None) -> int:
    from sphinx.cmd.build import build_main

    argv = list(sys.argv[1:] if argv is None else argv)
    start = time.perf_counter()
    digest = source_hash()
    stale = not STAMP.is_file() or STAMP.read_text().strip() != digest
    if stale and (DOCS / "auto_gallery").is_dir():
        print("docs: glide's sources changed since the last build: rebuilding every page and running every "
              "gallery script", file=sys.stderr)
        argv = ["-E", "-D", "sphinx_gallery_conf.run_stale_examples=True", *argv]
    code = build_main(["-W", "--keep-going", "-b", "html", *argv, str(DOCS), str(OUT)])
    # a build without the gallery leaves its pages without figures: the next build runs it again
    gallery_ran = not any(a.replace(" ", "").lower() in ("plot_gallery=0", "plot_gallery=false") for a in argv)
    if code == 0:
        STAMP.parent.mkdir(parents=True, exist_ok=True)
        STAMP.write_text((digest if gallery_ran else "the gallery did not run") + "\n")
    print(f"docs: {'built' if code == 0 else 'FAILED'} in {time.perf_counter() - start:.0f} s: "
          f"{OUT / 'index.html'}", file=sys.stderr)
    return code


def stop_gallery_workers() -> None:
    """End the gallery's joblib (loky) worker processes now: ``exit_process`` leaves with ``os._exit``, which
    skips joblib's own shutdown, and the idle workers would outlive the build for minutes.

    The workers are asked to stop and exit on their own (``kill_workers=False``), so that each releases
    what it holds (the semaphores of the process pools the gallery's scripts used), and joblib's
    memory-mapping folder of this process is deleted (``terminate``; its own atexit hook would not run after
    ``os._exit``): otherwise the resource trackers warn of "leaked" objects at the end of the build."""
    try:
        from joblib.externals.loky import reusable_executor
    except ImportError:
        return
    executor = getattr(reusable_executor, "_executor", None)  # the running one, if the gallery started it
    if executor is None:
        return
    if hasattr(executor, "terminate"):  # joblib's MemmappingExecutor: also deletes its memory-mapping folder
        executor.terminate(kill_workers=False)
    else:
        executor.shutdown(wait=True, kill_workers=False)


if __name__ == "__main__":
    from glidecore.fmu.process_exit import exit_process

    code = main()
    stop_gallery_workers()
    exit_process(code)
