"""A corpus of hostile inputs: every command, bad values, bad files, bad options, faults.

Each case runs ``mavsim`` as a subprocess under a memory limit (``RLIMIT_AS``) and a
timeout (:mod:`hostile.runner`) and must end with the expected exit code (2 for input, 1
for a fault of the environment), one line on stderr naming the culprit, no traceback,
nothing written in its working folder, and time and memory below a bound. Each test runs
its own case, so pytest-xdist spreads the corpus over its workers (as one module fixture
running every case, it kept one worker busy for a minute); the inputs and the trickling
server are built once per module on each worker.
"""

from __future__ import annotations

import os
import socket
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hostile.inputs import build
from hostile.runner import MAX_RSS_BYTES, Launcher, Outcome, run_mavsim


@dataclass(frozen=True)
class Case:
    """One hostile input: ``mavsim ARGV`` and what must come of it.

    ``{in}`` in an argument is the folder of inputs (:func:`hostile.inputs.build`) and
    ``{osm}`` the URL of a local OpenStreetMap server that trickles its answer.
    ``culprit`` must appear in the one line of stderr (for ``validate``, whose problems go
    to stdout, in stdout); ``max_s`` bounds the wall time. A case runs in a child forked
    from an interpreter that has imported the command line (:class:`hostile.runner.
    Launcher`), or, ``real``, in a new interpreter from start to exit.
    """

    id: str
    argv: tuple[str, ...]
    culprit: str
    code: int = 2
    env: dict[str, str] = field(default_factory=dict)
    stdout_path: str | None = None
    max_s: float = 30.0
    slow: bool = False
    real: bool = False

    @property
    def problems_on_stdout(self) -> bool:
        return self.argv[0] == "validate"


def c(id_: str, argv: str, culprit: str, **kw: object) -> Case:
    """A case from a command line split on spaces (``\\x20`` keeps a space in a value)."""
    return Case(id_, tuple(a.replace("\\x20", " ") for a in argv.split(" ")), culprit, **kw)


_SCENARIO_VALUES = [
    ("size_huge", "swarm.size"),
    ("size_zero", "swarm.size"),
    ("size_negative", "swarm.size"),
    ("size_text", "swarm.size"),
    ("size_float", "swarm.size"),
    ("size_null", "swarm.size"),
    ("size_list", "swarm.size"),
    ("size_bool", "swarm.size"),
    ("size_bigint", "swarm.size"),
    ("rows_1000", "1000 x 1000 grid"),
    ("rows_300", "300 x 300 grid"),
    ("rows_zero", "terrain.rows"),
    ("rows_huge", "terrain.rows"),
    ("spacing_negative", "terrain.spacing_m"),
    ("spacing_nan", "terrain.spacing_m"),
    ("spacing_inf", "terrain.spacing_m"),
    ("seed_2_63", "run.seed"),
    ("seed_negative", "run.seed"),
    ("seed_float", "run.seed"),
    ("reps_zero", "run.replications"),
    ("reps_huge", "run.replications"),
    ("reps_googol", "run.replications"),
    ("p_big", "errors.recognition"),
    ("p_negative", "errors.recognition"),
    ("p_nan", "errors.recognition"),
    ("p_text", "errors.advice"),
    ("loss_two", "radio.loss"),
    ("speed_zero", "swarm.speed_mps"),
    ("model_bad", "model"),
    ("engine_bad", "run.engine"),
    ("sweep_size_range", "sweep.swarm.size"),
    ("sweep_p_step", "sweep.errors.recognition"),
    ("sweep_cells", "100,100 cells"),
    ("sweep_unknown", "swarm.sise"),
    ("sweep_scalar", "sweep"),
    ("sweep_empty_list", "sweep.swarm.size"),
    ("sweep_bad_value", "sweep.swarm.size[1]"),
    ("sweep_inf_range", "sweep.errors.recognition"),
    ("unknown_section", "swarms"),
    ("unknown_key", "sise"),
    ("top_list", "top level"),
    ("top_scalar", "top level"),
    ("section_scalar", "swarm"),
    ("alias_bomb", "alias"),
    ("unsafe_tag", "tag"),
    ("deep_nesting", "deep"),
    ("nul_byte", "nul_byte.yaml"),
    ("duplicate_keys", "swarm"),
    ("not_utf8", "UTF-8"),
    ("empty", "empty"),
    ("only_comment", "empty"),
    ("tabs", "tabs.yaml"),
    ("bad_yaml", "bad_yaml.yaml"),
    ("binary", "binary.yaml"),
    ("graphml_no_file", "terrain.file"),
    ("legacy_on_file", "terrain.file"),
    ("terrain_dev_zero", "not a regular file"),
    ("terrain_missing", "no such file"),
    ("terrain_folder", "is a folder"),
    ("terrain_fifo", "not a regular file"),
    ("bbox_bad", "terrain.bbox"),
    ("point_bad", "terrain.point"),
    ("osm_two_sources", "got place, bbox"),
    ("ids_empty", "landmarks.ids"),
    ("ids_unknown", "nope"),
    ("tags_on_grid", "landmarks.select"),
    ("explicit_short", "mission.landmarks"),
    ("segments_too_many", "mission.segments"),
    ("fraction_zero", "landmarks.fraction"),
    ("blackout_bad", "faults.blackouts"),
    ("name_list", "name"),
]

#: Scenario-value cases run under ``run`` (stderr) and ``validate`` (stdout): they must
#: agree, so that validate OK implies that run does not fail on input. Both read the file
#: with the same ``load_scenario``: the validate twins are in the slow tier.
SCENARIO_CASES = [
    c(f"{cmd}-{name}", f"{cmd} {{in}}/{name}.yaml", culprit, slow=cmd == "validate")
    for name, culprit in _SCENARIO_VALUES
    for cmd in ("run", "validate")
]

_TERRAINS = [
    ("graphml/negative_length.graphml", "length_m -5"),
    ("graphml/zero_length.graphml", "length_m 0"),
    ("graphml/nan_length.graphml", "length_m"),
    ("graphml/text_length.graphml", "length_m is not a number"),
    ("graphml/x_abc.graphml", "node 'b' x is not a number"),
    ("graphml/x_nan.graphml", "node 'b' x"),
    ("graphml/y_inf.graphml", "node 'b' y"),
    ("graphml/x_far.graphml", "node 'b'"),
    ("graphml/no_xy.graphml", "no x/y"),
    ("graphml/tags_bad_json.graphml", "tags is not a JSON dict"),
    ("graphml/tags_list.graphml", "tags is not a JSON dict"),
    ("graphml/line_negative.graphml", "line"),
    ("graphml/flags_bad.graphml", "landmark_flags"),
    ("graphml/notes_bad.graphml", "notes"),
    ("graphml/osmnx_lat_1000.graphml", "lat=1000"),
    ("graphml/osmnx_no_xy.graphml", "no x/y"),
    ("graphml/osmnx_bad_crs.graphml", "unknown crs"),
    ("graphml/foreign.graphml", "not written by osmnx"),
    ("graphml/not_xml.graphml", "not_xml.graphml"),
    ("graphml/empty.graphml", "empty.graphml"),
    ("graphml/truncated.graphml", "truncated.graphml"),
    ("fifo.graphml", "not a regular file"),
    ("legacy/nan_coordinate", "vertices.txt:2"),
    ("legacy/inf_coordinate", "vertices.txt:2"),
    ("legacy/text_coordinate", "vertices.txt:2"),
    ("legacy/columns", "vertices.txt:1"),
    ("legacy/unknown_vertex", "n9n"),
    ("legacy/negative_weight", "edges.txt:1"),
    ("legacy/zero_weight", "edges.txt:1"),
    ("legacy/nan_weight", "edges.txt:1"),
    ("legacy/self_loop", "self-loop"),
    ("legacy/duplicate_vertex", "listed twice"),
    ("legacy/no_edges", "no edges"),
    ("legacy/missing_edges", "edges.txt"),
    ("legacy/fifo_vertices", "not a regular file"),
    ("osm/lat_1000.osm", "lat=1000"),
    ("osm/lon_500.osm", "lon=500"),
    ("osm/lat_text.osm", "lat_text.osm"),
    ("osm/lat_nan.osm", "lat_nan.osm"),
    ("osm/not_xml.osm", "not_xml.osm"),
    ("osm/empty.osm", "empty.osm"),
    ("osm/no_highways.osm", "highway"),
    ("osm/garbage.osm.bz2", "garbage.osm.bz2"),
    ("osm/truncated.osm.bz2", "truncated.osm.bz2"),
    ("fifo.osm", "not a regular file"),
]

#: Files that osmnx reads (its import alone takes seconds): the fast tier keeps a few of
#: them under run and validate, the rest are in the slow tier.
_OSMNX = ("osm/", "graphml/osmnx_")
_OSMNX_FAST_RUN = (
    "osm/lat_1000.osm",
    "osm/lon_500.osm",
    "osm/lat_nan.osm",
    "osm/not_xml.osm",
    "osm/garbage.osm.bz2",
    "graphml/osmnx_lat_1000.graphml",
    "graphml/osmnx_no_xy.graphml",
    "graphml/osmnx_bad_crs.graphml",
)
_OSMNX_FAST_VALIDATE = ("osm/lat_1000.osm", "graphml/osmnx_lat_1000.graphml")


def _slow_terrain(cmd: str, path: str) -> bool:
    fast = _OSMNX_FAST_RUN if cmd == "run" else _OSMNX_FAST_VALIDATE
    return path.startswith(_OSMNX) and path not in fast


#: Terrain files of every kind through ``--terrain``, under run and validate.
TERRAIN_CASES = [
    c(
        f"{cmd}-terrain-{path.replace('/', '-')}",
        f"{cmd} {{in}}/good.yaml --terrain {{in}}/{path}",
        culprit,
        slow=_slow_terrain(cmd, path),
    )
    for path, culprit in _TERRAINS
    for cmd in ("run", "validate")
]

OPTION_CASES = [
    # run
    c("run-seed-2**63", "run {in}/good.yaml --seed 9223372036854775808", "--seed"),
    c("run-seed-negative", "run {in}/good.yaml --seed -1", "--seed"),
    c("run-seed-text", "run {in}/good.yaml --seed seven", "--seed"),
    c("run-reps-zero", "run {in}/good.yaml -r 0", "--replications"),
    c("run-reps-1e11", "run {in}/good.yaml -r 100000000000", "--replications"),
    c("run-out-under-file", "run {in}/good.yaml --out {in}/file/sub", "--out"),
    c("run-out-proc", "run {in}/good.yaml --out /proc/mavsim-out", "--out"),
    c("run-out-sys", "run {in}/good.yaml --out /sys/mavsim-out", "--out"),
    c("run-out-is-file", "run {in}/good.yaml --out {in}/file", "--out"),
    c("run-engine-bad", "run {in}/good.yaml --engine warp", "--engine"),
    c("run-set-section", "run {in}/good.yaml --set swarm={size:\\x203}", "not a mapping of keys"),
    c("run-set-no-equals", "run {in}/good.yaml --set swarm.size", "KEY=VALUE"),
    c("run-set-unknown", "run {in}/good.yaml --set swarm.sise=3", "sise"),
    c("run-set-bad-yaml", "run {in}/good.yaml --set swarm.size=[", "swarm.size"),
    c("run-set-size-huge", "run {in}/good.yaml --set swarm.size=1000000000", "swarm.size"),
    c(
        "run-set-rows-1000",
        "run {in}/good.yaml --set terrain.rows=1000 --set terrain.cols=1000",
        "1000 x 1000 grid",
    ),
    c("run-terrain-dev-zero", "run {in}/good.yaml --terrain /dev/zero", "not a regular file"),
    c("run-terrain-missing", "run {in}/good.yaml --terrain {in}/nowhere.osm", "--terrain"),
    c("run-terrain-unknown-kind", "run {in}/good.yaml --terrain {in}/file", "--terrain"),
    c(
        "run-terrain-empty-folder",
        "run {in}/good.yaml --terrain {in}/a_folder.yaml",
        "vertices.txt",
    ),
    c("run-scenario-missing", "run {in}/nowhere.yaml", "no such file", real=True),
    c("run-scenario-folder", "run {in}/a_folder.yaml", "folder"),
    c("run-scenario-fifo", "run {in}/fifo.yaml", "not a regular file"),
    c("run-scenario-dev-zero", "run /dev/zero", "not a regular file"),
    c("run-scenario-big", "run {in}/big.yaml", "larger than"),
    # sweep
    c(
        "sweep-grid-size-1e12",
        "sweep {in}/good.yaml --grid swarm.size=1-1000000000000",
        "--grid swarm.size",
    ),
    c(
        "sweep-grid-p-1e-9",
        "sweep {in}/good.yaml --grid errors.recognition=0-1:1e-9",
        "--grid errors.recognition",
    ),
    c(
        "sweep-grid-cells",
        "sweep {in}/good.yaml --grid swarm.size=1-100 --grid errors.recognition=0-1:0.001",
        "cells",
    ),
    c(
        "sweep-grid-list-long",
        "sweep {in}/good.yaml --grid swarm.size=1-9000,10001-19000",
        "--grid swarm.size",
    ),
    c("sweep-grid-no-equals", "sweep {in}/good.yaml --grid swarm.size", "--grid"),
    c("sweep-grid-repeat", "sweep {in}/good.yaml --grid swarm.size=1,1", "listed twice"),
    c(
        "sweep-grid-twice",
        "sweep {in}/good.yaml --grid swarm.size=1 --grid swarm.size=3",
        "given twice",
    ),
    c(
        "sweep-grid-inf",
        "sweep {in}/good.yaml --grid errors.recognition=0-inf",
        "errors.recognition='0-inf'",  # the library names the key; the command adds --grid
    ),
    c(
        "sweep-grid-bad-value",
        "sweep {in}/good.yaml --grid swarm.size=0,1",
        "swarm.size",
        real=True,
    ),
    c("sweep-grid-unknown-key", "sweep {in}/good.yaml --grid swarm.sise=1,2", "swarm.sise"),
    c("sweep-reps-1e11", "sweep {in}/good.yaml -r 100000000000", "--replications"),
    c(
        "sweep-max-reps-1e15",
        "sweep {in}/good.yaml --target-ci 0.01 --max-replications 1000000000000000",
        "--max-replications",
    ),
    c("sweep-target-ci-nan", "sweep {in}/good.yaml --target-ci nan", "--target-ci"),
    c("sweep-target-ci-big", "sweep {in}/good.yaml --target-ci 5", "--target-ci"),
    c("sweep-chunk-zero", "sweep {in}/good.yaml --chunk-size 0", "--chunk-size"),
    c("sweep-dask-not-address", "sweep {in}/good.yaml --dask not\\x20an\\x20address", "--dask"),
    c("sweep-dask-http", "sweep {in}/good.yaml --dask http://127.0.0.1:8787", "--dask"),
    c("sweep-dask-no-port", "sweep {in}/good.yaml --dask tcp://127.0.0.1", "--dask"),
    c(
        "sweep-dask-workers-0",
        "sweep {in}/good.yaml --dask local --dask-workers 0",
        "--dask-workers 0",
    ),
    c("sweep-dask-workers-no-dask", "sweep {in}/good.yaml --dask-workers 2", "--dask-workers"),
    c("sweep-workers-0", "sweep {in}/good.yaml --workers 0", "--workers"),
    c("sweep-workers-huge", "sweep {in}/good.yaml --workers 100000", "--workers"),
    c("sweep-out-under-file", "sweep {in}/good.yaml --out {in}/file/sub", "--out"),
    c("sweep-out-proc", "sweep {in}/good.yaml --out /proc/mavsim-sweep", "--out"),
    c("sweep-yaml-range", "sweep {in}/sweep_size_range.yaml", "sweep.swarm.size"),
    # theory
    c("theory-m-1e8-range", "theory --m 1-100000000", "--m"),
    c("theory-m-1e8", "theory --m 100000000", "--m"),
    c("theory-m-zero", "theory --m 0", "--m"),
    c("theory-m-text", "theory --m many", "--m"),
    c("theory-m-empty", "theory --m ,", "--m"),
    c("theory-p-inf", "theory --p 0-inf", "--p"),
    c("theory-p-nan", "theory --p nan", "--p"),
    c("theory-p-two", "theory --p 2", "--p"),
    c("theory-p-step", "theory --p 0-1:1e-9", "--p"),
    c("theory-rows", "theory --m 1-10000 --p 0-1:0.01", "rows"),
    c("theory-k-zero", "theory --k 0", "--k"),
    c("theory-k-huge", "theory --k 100000000000000000000", "k"),
    c("theory-q-no-k", "theory --q 0.1", "--q"),
    c("theory-optimum-m-huge", "theory --table optimum --m 100000000", "--m"),
    c("theory-clt-tie", "theory --table clt --tie random", "--tie"),
    # replay
    c("replay-dpi-1e5", "replay {in}/good.yaml --dpi 100000", "--dpi"),
    c("replay-dpi-zero", "replay {in}/good.yaml --dpi 0", "--dpi"),
    c("replay-frames-1e9", "replay {in}/good.yaml --max-frames 1000000000", "--max-frames"),
    c("replay-frames-memory", "replay {in}/good.yaml --max-frames 9000 --dpi 300", "--max-frames"),
    c("replay-frames-one", "replay {in}/good.yaml --max-frames 1", "--max-frames"),
    c("replay-fps-zero", "replay {in}/good.yaml --fps 0", "--fps"),
    c("replay-fps-nan", "replay {in}/good.yaml --fps nan", "--fps"),
    c("replay-seed-2**63", "replay {in}/good.yaml --seed 9223372036854775808", "--seed"),
    c("replay-replication-negative", "replay {in}/good.yaml --replication -1", "--replication"),
    c("replay-out-proc", "replay {in}/good.yaml -o /proc/x.gif", "--out"),
    c("replay-out-folder", "replay {in}/good.yaml -o {in}/a_folder.yaml", "--out"),
    c("replay-scenario-fifo", "replay {in}/fifo.yaml", "not a regular file"),
    # plan
    c("plan-verify-1e11", "plan {in}/good.yaml --target 0.9 --verify 100000000000", "--verify"),
    c("plan-verify-zero", "plan {in}/good.yaml --target 0.9 --verify 0", "--verify"),
    c("plan-target-two", "plan --target 2 --p 0.1 --q 0.1 --k 3", "--target"),
    c("plan-max-m-huge", "plan --target 0.9 --p 0.1 --q 0.1 --k 3 --max-m 1000000000", "--max-m"),
    c("plan-p-two", "plan --target 0.9 --p 2 --q 0.1 --k 3", "--p"),
    c("plan-no-scenario", "plan --target 0.9", "--p"),
    c("plan-plot-format", "plan --target 0.9 --p 0.1 --q 0.1 --k 3 --plot out.bmp", "--plot"),
    # show, validate, report, plot, top level
    c("show-plot-proc", "show {in}/good.yaml --plot /proc/x.png", "--plot"),
    c("show-plot-format", "show {in}/good.yaml --plot out.bmp", "--plot"),
    c(
        "show-terrain-negative",
        "show {in}/good.yaml --terrain {in}/graphml/negative_length.graphml",
        "length_m -5",
    ),
    c("show-scenario-dev-zero", "show /dev/zero", "not a regular file"),
    c("validate-fifo", "validate {in}/fifo.yaml", "not a regular file"),
    c(
        "validate-set-section",
        "validate {in}/good.yaml --set swarm={size:\\x203}",
        "not a mapping of keys",
    ),
    c("report-missing", "report {in}/nowhere", "nowhere"),
    c("report-file", "report {in}/file", "file"),
    c("plot-missing", "plot --kind error-vs-m {in}/nowhere", "nowhere"),
    # output paths refused before any work (paper would sweep for minutes first)
    c("paper-out-under-file", "paper --quick --out {in}/file/sub", "--out"),
    c("paper-out-proc", "paper --quick --out /proc/mavsim-paper", "--out"),
    c("plot-out-under-file", "plot --kind gain -o {in}/file/gain.png", "--out"),
    c(
        "plan-plot-under-file",
        "plan {in}/good.yaml --target 0.9 --verify 200 --plot {in}/file/plan.png",
        "--plot",
    ),
    c("view-out-under-file", "view {in} -o {in}/file/view.html", "--out"),
    c("unknown-command", "fly-to-the-moon", "invalid choice", real=True),
]

ENVIRONMENT_CASES = [
    c(
        "env-memory-limit-text",
        "run {in}/good.yaml",
        "MAVSIM_MEMORY_LIMIT_GB",
        env={"MAVSIM_MEMORY_LIMIT_GB": "lots"},
    ),
    c(
        "env-memory-limit-tiny",
        "run {in}/good.yaml",
        "MAVSIM_MEMORY_LIMIT_GB",
        env={"MAVSIM_MEMORY_LIMIT_GB": "0.0000001"},
    ),
    c(
        "env-osm-timeout-text",
        "run {in}/good.yaml --set terrain.kind=osm --set terrain.bbox=[7,45,7.01,45.01]",
        "MAVSIM_OSM_TIMEOUT_S",
        env={"MAVSIM_OSM_TIMEOUT_S": "soon"},
    ),
    c(
        "env-osm-timeout-negative",
        "run {in}/good.yaml --set terrain.kind=osm --set terrain.bbox=[7,45,7.01,45.01]",
        "MAVSIM_OSM_TIMEOUT_S",
        env={"MAVSIM_OSM_TIMEOUT_S": "-1"},
    ),
    c(
        "env-osm-trickle-deadline",
        "run {in}/good.yaml --set terrain.kind=osm --set terrain.bbox=[7,45,7.01,45.01]",
        "deadline of 1 s",
        env={"MAVSIM_OSM_TIMEOUT_S": "1", "MAVSIM_OVERPASS_URL": "{osm}/api"},
        max_s=15.0,
    ),
    c(
        "env-stdout-full-theory",
        "theory --m 1-500",
        "No space left on device",
        code=1,
        stdout_path="/dev/full",
        real=True,  # the interpreter's own exit flushes stdout too
    ),
    c(
        "env-stdout-full-validate",
        "validate {in}/good.yaml",
        "No space left on device",
        code=1,
        stdout_path="/dev/full",
        real=True,  # the interpreter's own exit flushes stdout too
    ),
]

CASES = [*SCENARIO_CASES, *TERRAIN_CASES, *OPTION_CASES, *ENVIRONMENT_CASES]
FAST = [k for k in CASES if not k.slow]
SLOW = [k for k in CASES if k.slow]


def test_the_corpus_is_big_and_distinct() -> None:
    assert len(FAST) >= 150
    assert 0 < sum(case.real for case in FAST) < len(FAST)
    assert len({case.id for case in CASES}) == len(CASES)
    assert len({(case.argv, tuple(sorted(case.env.items()))) for case in CASES}) == len(CASES)


class _Trickle:
    """An HTTP server that answers one byte every 0.2 s, forever: a per-read timeout (the
    deadline or less, 1 s in the corpus) never fires, only the deadline of the whole
    download does."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.url = f"http://127.0.0.1:{self.sock.getsockname()[1]}"
        self.stop = threading.Event()
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        self.sock.settimeout(0.5)
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            threading.Thread(target=self._trickle, args=(conn,), daemon=True).start()

    def _trickle(self, conn: socket.socket) -> None:
        with conn:
            try:
                conn.recv(65536)
                conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n\r\n")
                while not self.stop.wait(0.2):
                    conn.sendall(b" ")
            except OSError:
                pass

    def close(self) -> None:
        self.stop.set()
        self.sock.close()


def _expand(text: str, inputs: Path, osm: str) -> str:
    return text.replace("{in}", str(inputs)).replace("{osm}", osm)


@dataclass(frozen=True)
class Corpus:
    """The inputs of the cases and the server they may talk to, shared by the module."""

    root: Path
    inputs: Path
    osm_url: str
    listing: tuple[str, ...]
    launcher: Launcher

    def run(self, case: Case) -> Outcome:
        """Run one case in a subprocess; check that it left the inputs as they were."""
        start = run_mavsim if case.real else self.launcher.run
        got = start(
            [_expand(a, self.inputs, self.osm_url) for a in case.argv],
            self.root / "runs" / case.id,
            env={k: _expand(v, self.inputs, self.osm_url) for k, v in case.env.items()},
            stdout_path=case.stdout_path,
            timeout_s=max(case.max_s * 2, 60.0),
        )
        if os.environ.get("HOSTILE_TIMES"):  # one line per case, for finding slow ones
            with open(os.environ["HOSTILE_TIMES"], "a") as fh:
                fh.write(
                    f"{got.cpu_s:6.2f} {got.wall_s:6.2f} {got.max_rss_bytes / 2**20:5.0f} "
                    f"{got.code} {case.id}\n"
                )
        assert _listing(self.inputs) == self.listing, "a case wrote into the inputs"
        return got


def _listing(folder: Path) -> tuple[str, ...]:
    return tuple(sorted(str(p) for p in folder.rglob("*")))


@pytest.fixture(scope="module")
def corpus(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Corpus]:
    root = tmp_path_factory.mktemp("hostile")
    inputs = build(root / "inputs")
    server = _Trickle()
    try:
        with Launcher(root / "launcher") as launcher:
            yield Corpus(root, inputs, server.url, _listing(inputs), launcher)
    finally:
        server.close()


@pytest.mark.parametrize(
    "argv",
    [
        ("theory", "--m", "1-3", "--p", "0.1"),
        ("run", "{in}/size_zero.yaml"),
        ("run", "{in}/good.yaml", "--terrain", "{in}/graphml/negative_length.graphml"),
        ("fly",),
    ],
    ids=["theory", "refused", "terrain-refused", "argparse"],
)
def test_a_forked_child_ends_as_a_new_interpreter_does(
    argv: tuple[str, ...], corpus: Corpus, tmp_path: Path
) -> None:
    """The launcher's child and ``python -m mavsim`` give the same code and streams (the
    child has mavsim's modules preloaded, the new interpreter imports them itself)."""
    args = [_expand(a, corpus.inputs, corpus.osm_url) for a in argv]
    forked = corpus.launcher.run(args, tmp_path / "forked")
    real = run_mavsim(args, tmp_path / "real")
    assert (forked.code, forked.stdout, forked.stderr) == (real.code, real.stdout, real.stderr)
    assert forked.written == real.written == ()


@pytest.mark.parametrize("case", FAST, ids=[k.id for k in FAST])
def test_hostile_input(case: Case, corpus: Corpus) -> None:
    check(case, corpus.run(case))


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW, ids=[k.id for k in SLOW])
def test_hostile_input_slow(case: Case, corpus: Corpus) -> None:
    check(case, corpus.run(case))


def check(case: Case, got: Outcome) -> None:
    """The promises of the error path, for one case."""
    assert got.code is not None, f"hung: killed after {got.wall_s:.0f} s"
    assert "Traceback" not in got.stderr + got.stdout
    lines = got.stderr.strip().splitlines()
    assert len(lines) == 1, f"stderr is not one line: {got.stderr!r}"
    # validate lists the problems on stdout and sums them up on stderr
    assert lines[0].startswith("mavsim validate: " if case.problems_on_stdout else "mavsim")
    shown = got.stdout if case.problems_on_stdout and case.code == 2 else lines[0]
    assert case.culprit in shown, f"{case.culprit!r} not named in {shown!r}"
    assert got.code == case.code, got.stderr
    assert got.written == (), f"wrote {got.written}"
    assert got.wall_s < case.max_s, f"took {got.wall_s:.1f} s"
    assert got.max_rss_bytes < MAX_RSS_BYTES, f"used {got.max_rss_bytes / 2**20:.0f} MiB"
