"""The ``morph-app distances``, ``nearest`` and ``mean`` subcommands (issues 18, 19).

Parsers are built without importing numpy, numba or scipy; the ``run_*`` functions check
their arguments, then read the inputs, then check the outputs, and only then solve. Outputs
never replace an existing file without ``--overwrite`` (nor ever an input) and are written
atomically (``morph_app.io.atomic``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..core.errors import InputError
from .options import add_solver_arguments, solve_options_from_args

__all__ = ["add_distances_parser", "run_distances", "add_nearest_parser", "run_nearest",
           "add_mean_parser", "run_mean", "collection_files"]

CLIP_SUFFIX = ".bvh"
OUT_SUFFIXES = (".csv", ".npy")
MEAN_SUFFIXES = (".csv", ".txt", ".npy", ".json", ".svg")
#: default bound on the solves of one command (``--max-pairs``): 1 000 curves' matrix
MAX_PAIRS = 500_000


def _collection_arguments(p: argparse.ArgumentParser, overwrite: str,
                          cache: bool = True) -> None:
    """The solver options every command shares, then landmarks, workers, the cache of
    solved pairs (``cache``: not for the mean, whose alignments change every step) and
    ``--overwrite`` with the help ``overwrite``."""
    add_solver_arguments(p)
    p.add_argument("--landmarks", metavar="FILE",
                   help='JSON {"file name": {"label": parameter, ...}, ...}; a pair uses '
                        "the labels both curves carry")
    p.add_argument("--jobs", type=int, default=None,
                   help="local worker processes (default: all cores; 1: serial; at most "
                        "two per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask cluster (tcp://host:8786; needs morph-app[cluster])")
    if cache:
        p.add_argument("--cache", metavar="PATH",
                       help="resumable store of solved pairs (created, then reused and "
                            "extended; an existing file that is not such a cache is "
                            "refused, never replaced)")
        p.add_argument("--max-pairs", type=int, default=MAX_PAIRS, metavar="N",
                       help=f"refuse to start more than N solves (default {MAX_PAIRS}; "
                            "each takes about 10-100 ms a core)")
    p.add_argument("--overwrite", action="store_true", help=overwrite)


def _sampling_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sampling", choices=("as-given", "arc-length"), default="as-given",
                   help="as-given (default): each curve as its file samples it; arc-length: "
                        "every curve resampled evenly in arc length to --samples points "
                        "first, for collections sampled unevenly (not for .bvh clips)")


def add_distances_parser(sub) -> argparse.ArgumentParser:
    """Add ``distances FILES_OR_FOLDER... --out D.csv|D.npy [options]``."""
    p = sub.add_parser(
        "distances", help="elastic distances between many curves or clips",
        description="The elastic distance matrix of a collection: curve files (.csv .txt "
                    ".npy .json .svg) or BVH clips, listed or as folders. Entry (i, j), "
                    "i < j, is the distance of 'morph-app match' with file i as the source. "
                    "CSV output has the file names as header and first column.")
    p.add_argument("inputs", nargs="+", metavar="FILES_OR_FOLDER",
                   help="curve files, .bvh clips or folders of them")
    p.add_argument("--out", required=True, metavar="D.csv|D.npy", help="the matrix")
    _collection_arguments(p, "replace an existing output file (never an input)")
    _sampling_argument(p)
    return p


def add_nearest_parser(sub) -> argparse.ArgumentParser:
    """Add ``nearest QUERY FILES_OR_FOLDER... [-k K] [--json OUT|-] [options]``."""
    p = sub.add_parser(
        "nearest", help="the curves of a collection nearest to a query",
        description="The k members of a collection nearest to a query curve or clip in "
                    "elastic distance (the query is the source of every match), as a table "
                    "or as JSON.")
    p.add_argument("query", help="the query curve file or .bvh clip (with --distances: "
                                 "its name, file or row in the matrix)")
    p.add_argument("inputs", nargs="*", metavar="FILES_OR_FOLDER",
                   help="the collection: curve files, .bvh clips or folders of them (with "
                        "--distances, optional: the items to rank; default every other "
                        "item of the matrix)")
    p.add_argument("-k", type=int, default=5, help="how many (default 5)")
    p.add_argument("--json", metavar="OUT|-", help="write the hits as JSON ('-' = stdout)")
    p.add_argument("--distances", metavar="D.csv|D.npy",
                   help="answer from a matrix 'morph-app distances' saved: nothing is solved "
                        "(the solver options, --landmarks, --sampling, --cache and --scheduler "
                        "do not apply)")
    _collection_arguments(p, "replace an existing --json file (never an input)")
    _sampling_argument(p)
    return p


def add_mean_parser(sub) -> argparse.ArgumentParser:
    """Add ``mean FILES_OR_FOLDER... --out MEAN [--json OUT|-] [options]``."""
    p = sub.add_parser(
        "mean", help="the elastic (Karcher) mean of a collection of curves",
        description="The Karcher mean of curve files in the SRV shape space (each curve "
                    "aligned to the mean by the options of 'morph-app match'), written as a "
                    "curve file: .csv .txt .npy .json (with parameters) or .svg. With "
                    "--landmarks, the mean carries the labels every curve has.")
    p.add_argument("inputs", nargs="+", metavar="FILES_OR_FOLDER",
                   help="curve files or folders of them")
    p.add_argument("--out", required=True, metavar="MEAN", help="the mean curve")
    p.add_argument("--json", metavar="OUT|-",
                   help="write the summary as JSON: each curve's distance to the mean, the "
                        "mean's landmarks, the history ('-' = stdout)")
    p.add_argument("--tol", type=float, default=1e-4,
                   help="stop once the gradient norm is below this (radians; default 1e-4)")
    p.add_argument("--max-steps", type=int, default=50, help="most Karcher steps (default 50)")
    _collection_arguments(p, "replace existing output files (never an input)", cache=False)
    return p


# -- inputs ----------------------------------------------------------------------------------
def collection_files(inputs) -> list[Path]:
    """Files of a collection: listed files as given, folders' curve or clip files by name."""
    from ..io import CURVE_SUFFIXES
    from ..io.collection_files import collection_files as files_of

    return files_of(inputs, tuple(CURVE_SUFFIXES) + (CLIP_SUFFIX,))


def _names(files: list[Path]) -> list[str]:
    names = [f.name for f in files]
    if len(set(names)) < len(names):
        names = [str(f) for f in files]
    return names


def _load(path: Path, closed: bool):
    if path.suffix.lower() == CLIP_SUFFIX:
        from ..motion.bvh import read_bvh

        return read_bvh(path)
    from ..io.collection_files import load_item

    return load_item(path, closed)


def _check_jobs(args) -> None:
    from ..runtime.worker_pool import check_jobs

    if args.jobs is not None and args.scheduler:
        raise InputError("give either --jobs (local processes) or --scheduler, not both")
    if args.jobs is not None:
        try:
            check_jobs(args.jobs, None)
        except InputError as exc:
            raise InputError(f"--{exc}") from None


#: seconds for every step of reaching a Dask scheduler (connect, its handshake, the client)
SCHEDULER_TIMEOUT = 10.0
#: a scheduler's handshake is a few hundred bytes; anything claiming more is not one
_MAX_HANDSHAKE = 2**20


def _probe_scheduler(address: str, timeout: float) -> None:
    """Check that ``tcp://host:port`` answers like a Dask scheduler, within ``timeout``.

    A scheduler sends its handshake (an 8-byte length, then that many bytes) as soon as it
    accepts a connection; ``distributed`` itself waits for it without a deadline and reads
    any length it is given. So a peer that accepts and never answers, or answers with
    something else (an HTTP server), is refused here with exit 2 before the client starts.
    Other schemes (``tls://``, ``inproc://``) are left to ``distributed``.
    """
    import socket
    import struct

    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return
    host, _, port_text = rest.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_text)
    except ValueError:
        raise InputError(f"--scheduler: {address!r} is not host:port (e.g. "
                         "tcp://10.0.0.5:8786)") from None
    deadline = time.monotonic() + timeout

    def left() -> float:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise TimeoutError
        return remaining

    def read(sock, n: int) -> bytes:
        data = b""
        while len(data) < n:
            sock.settimeout(left())
            got = sock.recv(n - len(data))
            if not got:
                raise ConnectionError("the peer closed the connection")
            data += got
        return data

    try:
        with socket.create_connection((host, port), timeout=left()) as sock:
            size = struct.unpack("<Q", read(sock, 8))[0]
            if not 0 < size <= _MAX_HANDSHAKE:
                raise InputError(f"--scheduler: {address} answers, but not as a Dask "
                                 "scheduler does (is it an HTTP server or another service?)")
            read(sock, size)
    except TimeoutError:
        raise InputError(f"--scheduler: {address} did not answer as a Dask scheduler "
                         f"within {timeout:g} s") from None
    except OSError as exc:
        raise InputError(f"--scheduler: cannot reach the Dask scheduler at {address} "
                         f"({exc.strerror or exc})") from None


class _Client:
    """A Dask client for ``--scheduler`` (or none), closed on exit."""

    def __init__(self, address: str | None):
        self.address = address
        self.client = None

    def __enter__(self):
        if not self.address:
            return None
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs dask.distributed: pip install "
                             "'morph-app[cluster]'") from None
        _probe_scheduler(self.address, SCHEDULER_TIMEOUT)
        try:
            self.client = Client(self.address, timeout=f"{SCHEDULER_TIMEOUT:g}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: cannot reach the Dask scheduler at "
                             f"{self.address} ({exc})") from None
        return self.client

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()


class _ProgressBar:
    """``progress(done, total)`` drawn on stderr when it is a terminal."""

    def __init__(self, what: str):
        self.what = what
        self.active = sys.stderr.isatty()

    def __call__(self, done: int, total: int) -> None:
        if not self.active or total == 0:
            return
        width = 30
        full = int(width * done / total)
        sys.stderr.write(f"\r{self.what} [{'#' * full}{'.' * (width - full)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _check_pairs(args, pairs: int) -> None:
    """The bound on solves (``--max-pairs``), said before any file is read."""
    most = args.max_pairs
    if most < 1:
        raise InputError(f"--max-pairs must be at least 1, got {most}")
    if pairs > most:
        raise InputError(f"{pairs} pairs to solve, more than --max-pairs {most} (raise it to "
                         "run them all, or split the collection)")


def _check_outputs(args, files: dict, inputs: list[Path]) -> None:
    """Every output — ``--out``, ``--json``, ``--cache`` — under one rule, before any work.

    The inputs are the curve files and the ``--landmarks`` file: none of them is ever
    replaced, whatever ``--overwrite`` says.
    """
    from ..io.outputs import check_outputs

    inputs = list(inputs) + ([Path(args.landmarks)] if args.landmarks else [])
    check_outputs(files, overwrite=args.overwrite, inputs=inputs)
    if getattr(args, "cache", None):
        from ..collections.cache import check_cache_file

        check_cache_file(args.cache, inputs=inputs, outputs=list(files.values()))


class _CacheSaves:
    """Records a failed final save of ``--cache`` (a ``CacheSaveWarning``) instead of showing
    it; :meth:`check` then exits 2, after the result was written. Every other warning is
    shown as it comes."""

    def __init__(self, cache):
        self.cache = cache
        self.failed: list[str] = []

    def __enter__(self):
        import warnings

        from ..collections.cache import CacheSaveWarning

        self._shown = warnings.showwarning

        def show(message, category, *args, **kwargs):
            if issubclass(category, CacheSaveWarning):
                self.failed.append(str(message))
            else:
                self._shown(message, category, *args, **kwargs)

        warnings.showwarning = show
        return self

    def __exit__(self, *exc):
        import warnings

        warnings.showwarning = self._shown
        return False

    def check(self) -> None:
        if self.failed:
            raise InputError(self.failed[0])


def _prepare(args, files: list[Path], names: list[str]):
    """Arguments, then inputs: options, loaded items and landmarks."""
    _check_jobs(args)
    options = solve_options_from_args(args, bool(args.landmarks))
    from ..collections.inputs import Named

    # named by their files, so a message says "b.csv", not "curve 1"
    items = [Named(_load(f, args.closed), name) for f, name in zip(files, names, strict=True)]
    landmarks = None
    if args.landmarks:
        from ..io.collection_files import read_landmarks

        landmarks = read_landmarks(args.landmarks, files, names)
    return options, items, landmarks


# -- distances -------------------------------------------------------------------------------
def _matrix_csv(D, names: list[str]) -> str:
    import csv
    import io as _io

    buf = _io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["name", *names])
    for name, row in zip(names, D, strict=True):
        writer.writerow([name, *(repr(float(v)) for v in row)])
    return buf.getvalue()


def run_distances(args) -> int:
    """Run ``morph-app distances``: arguments, inputs, output check, then the matrix."""
    out = Path(args.out)
    if out.suffix.lower() not in OUT_SUFFIXES:
        raise InputError(f"--out must end in .csv or .npy, got {out.name}")
    files = collection_files(args.inputs)
    if len(files) < 2:
        raise InputError(f"a distance matrix needs at least 2 curves, got {len(files)}")
    names = _names(files)
    n = len(names)
    _check_pairs(args, n * (n - 1) // 2)
    options, items, landmarks = _prepare(args, files, names)
    _check_outputs(args, {"--out": out}, files)

    from ..collections.distances import distance_matrix
    from ..io.atomic import atomic_target, atomic_write_text

    started = time.perf_counter()
    with _Client(args.scheduler) as client, _CacheSaves(args.cache) as saves:
        D = distance_matrix(items, landmarks=landmarks, closed=args.closed or None, names=names,
                            jobs=args.jobs if client is None else None, client=client,
                            cache=args.cache, progress=_ProgressBar("distances"),
                            sampling=args.sampling, options=options)
        seconds = time.perf_counter() - started
        if out.suffix.lower() == ".csv":
            atomic_write_text(out, _matrix_csv(D, names))
        else:
            import numpy as np

            with atomic_target(out) as tmp, open(tmp, "wb") as fh:
                np.save(fh, D, allow_pickle=False)
        print(f"wrote {out}: {n} curves, {n * (n - 1) // 2} pairs in {seconds:.1f} s")
    saves.check()
    return 0


# -- nearest ---------------------------------------------------------------------------------
def run_nearest(args) -> int:
    """Run ``morph-app nearest``: arguments, inputs, output check, then the search."""
    from ..collections.retrieval import MAX_K

    if not 1 <= args.k <= MAX_K:
        raise InputError(f"-k must be between 1 and {MAX_K}, got {args.k}")
    if getattr(args, "distances", None):
        return _nearest_from_matrix(args)
    if not args.inputs:
        raise InputError("nearest needs the collection: curve files or folders (or "
                         "--distances D.csv, a matrix saved by 'morph-app distances')")
    query_file = Path(args.query)
    if not query_file.is_file():
        raise InputError(f"{query_file}: no such file")
    files = collection_files(args.inputs)
    names = [query_file.name] + _names(files)
    _check_pairs(args, len(files))
    options, items, landmarks = _prepare(args, [query_file] + files, names)
    _check_outputs(args, {"--json": args.json}, [query_file] + files)

    from ..collections.retrieval import nearest

    with _Client(args.scheduler) as client, _CacheSaves(args.cache) as saves:
        hits = nearest(items[0], items[1:], k=args.k,
                       landmarks=landmarks[1:] if landmarks else None,
                       query_landmarks=landmarks[0] if landmarks else None,
                       closed=args.closed or None, jobs=args.jobs if client is None else None,
                       client=client, cache=args.cache, progress=_ProgressBar("nearest"),
                       sampling=args.sampling, options=options)
    return _report_hits(args, names[0], names[1:], hits, saves.check)


def _nearest_from_matrix(args) -> int:
    """``nearest QUERY [MEMBERS...] --distances D.csv``: ranked from the saved matrix."""
    unused = [flag for flag, value in (("--cache", getattr(args, "cache", None)),
                                       ("--landmarks", args.landmarks),
                                       ("--scheduler", args.scheduler),
                                       ("--sampling", args.sampling != "as-given"))
              if value]
    if unused:
        raise InputError(f"--distances answers from the saved matrix; {', '.join(unused)} "
                         "would not be used")
    from ..collections.labelled import read_distance_matrix
    from ..collections.retrieval import nearest_in_matrix

    matrix = Path(args.distances)
    if not matrix.is_file():
        raise InputError(f"--distances {matrix}: no such file")
    D = read_distance_matrix(matrix)
    query = _matrix_item(D, args.query, matrix)
    among = None
    if args.inputs:
        members = [item for arg in args.inputs
                   for item in (collection_files([arg]) if Path(arg).is_dir() else [arg])]
        among = [_matrix_item(D, str(m), matrix) for m in members]
    _check_outputs(args, {"--json": args.json}, [matrix])
    hits = nearest_in_matrix(D, query, among, args.k)
    names = list(D.names or ())  # a matrix read from a file always has its names
    member_names = names if among is None else [names[r] for r in among]
    return _report_hits(args, names[query], member_names, hits, lambda: None)


def _matrix_item(D, text: str, matrix: Path) -> int:
    """The row of a saved matrix that ``text`` names: an item's name, a file whose name is
    one (the matrix of a folder is labelled by file names), or a row number."""
    names = list(D.names)
    for candidate in (text, Path(text).name):
        if names.count(candidate) == 1:
            return names.index(candidate)
        if names.count(candidate) > 1:
            raise InputError(f"{matrix}: {names.count(candidate)} items are named "
                             f"{candidate!r}; give the row number")
    if text.isdigit() and int(text) < len(names):
        return int(text)
    shown = ", ".join(names[:5]) + (", …" if len(names) > 5 else "")
    raise InputError(f"{matrix}: no item named {text!r} (its items: {shown})")


def _report_hits(args, query_name: str, member_names: list[str], hits, check) -> int:
    """The hits as a table, or as JSON to ``--json``; ``check()`` before exit 0."""
    rows = [{"rank": r + 1, "index": h.index, "name": member_names[h.index],
             "distance": h.distance} for r, h in enumerate(hits)]
    if args.json:
        from ..io.strict_json import strict_json_text

        text = strict_json_text({"query": query_name, "hits": rows})
        if args.json == "-":
            sys.stdout.write(text)
            check()
            return 0
        from ..io.atomic import atomic_write_text

        atomic_write_text(args.json, text)
    width = max(len(r["name"]) for r in rows)
    print(f"{'rank':>4}  {'distance':>10}  {'name':<{width}}")
    for r in rows:
        print(f"{r['rank']:>4}  {r['distance']:>10.6f}  {r['name']:<{width}}")
    check()
    return 0


# -- mean ------------------------------------------------------------------------------------
def run_mean(args) -> int:
    """Run ``morph-app mean``: arguments, inputs, output checks, then the Karcher mean."""
    out = Path(args.out)
    if out.suffix.lower() not in MEAN_SUFFIXES:
        raise InputError(f"--out must end in {', '.join(MEAN_SUFFIXES)}, got {out.name}")
    files = collection_files(args.inputs)
    clips = [f.name for f in files if f.suffix.lower() == CLIP_SUFFIX]
    if clips:
        raise InputError(f"morph-app mean averages curves; {clips[0]} is a motion clip "
                         "(use the Python API, morph_app.elastic_mean, for clips)")
    names = _names(files)
    options, items, landmarks = _prepare(args, files, names)
    _check_outputs(args, {"--out": out, "--json": args.json}, files)

    from ..collections.mean import elastic_mean
    from ..io import save_curve
    from ..io.atomic import atomic_write_text

    started = time.perf_counter()
    shown = _MeanProgress()
    with _Client(args.scheduler) as client:
        m = elastic_mean(items, landmarks=landmarks, closed=args.closed or None, tol=args.tol,
                         max_steps=args.max_steps,
                         jobs=args.jobs if client is None else None, client=client,
                         progress=shown, options=options)
    shown.end()
    seconds = time.perf_counter() - started
    save_curve(out, m.mean)
    summary = {
        "mean": str(out), "curves": names, "closed": bool(m.mean.closed),
        "distances": [float(v) for v in m.distances], "landmarks": dict(m.landmarks),
        "history": [float(v) for v in m.history],
        "gradient_norms": [float(v) for v in m.gradient_norms],
        "converged": bool(m.converged), "seconds": seconds,
    }
    if args.json:
        from ..io.strict_json import strict_json_text

        text = strict_json_text(summary)
        if args.json == "-":
            sys.stdout.write(text)
            return 0
        atomic_write_text(args.json, text)
    state = "converged" if m.converged else "not converged"
    print(f"wrote {out}: the mean of {len(names)} curves ({state} after "
          f"{len(m.history) - 1} steps, F = {m.history[-1]:.6g}) in {seconds:.1f} s")
    return 0


class _MeanProgress:
    """``progress(step, F)`` drawn on stderr when it is a terminal."""

    def __init__(self):
        self.active = sys.stderr.isatty()

    def __call__(self, step: int, value: float) -> None:
        if self.active:
            sys.stderr.write(f"\rmean: step {step}, F = {value:.6g}   ")
            sys.stderr.flush()
            self.drawn = True

    def end(self) -> None:
        """End the progress line, so that what follows starts on a line of its own."""
        if self.active and getattr(self, "drawn", False):
            sys.stderr.write("\n")
            sys.stderr.flush()
