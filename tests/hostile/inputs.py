"""The hostile inputs of the corpus: files built fresh in a folder for every test session.

Each builder writes small files; nothing is copied from outside the repository (the OSM
variants start from ``tests/fixtures/blocks.osm``).
"""

from __future__ import annotations

import bz2
import os
import re
from pathlib import Path

import networkx as nx

REPO = Path(__file__).resolve().parents[2]
BLOCKS_OSM = REPO / "tests" / "fixtures" / "blocks.osm"

#: A scenario that runs in well under a second: every hostile scenario changes one thing.
GOOD = """\
terrain: {kind: grid, rows: 3, cols: 3}
swarm: {size: 3}
mission: {segments: 2}
run: {replications: 2}
"""

#: Scenario files: name -> text (or bytes). One fault each.
SCENARIOS: dict[str, str | bytes] = {
    "good.yaml": GOOD,
    "size_huge.yaml": "swarm: {size: 1000000000}\n",
    "size_zero.yaml": "swarm: {size: 0}\n",
    "size_negative.yaml": "swarm: {size: -3}\n",
    "size_text.yaml": "swarm: {size: five}\n",
    "size_float.yaml": "swarm: {size: 2.5}\n",
    "size_null.yaml": "swarm: {size: null}\n",
    "size_list.yaml": "swarm: {size: [1, 2]}\n",
    "size_bool.yaml": "swarm: {size: true}\n",
    "size_bigint.yaml": "swarm: {size: " + "9" * 400 + "}\n",
    "rows_1000.yaml": "terrain: {rows: 1000, cols: 1000}\n",
    "rows_300.yaml": "terrain: {rows: 300, cols: 300}\nmission: {kind: tour}\n",
    "rows_zero.yaml": "terrain: {rows: 0}\n",
    "rows_huge.yaml": "terrain: {rows: 100000000000000000000}\n",
    "spacing_negative.yaml": "terrain: {spacing_m: -1}\n",
    "spacing_nan.yaml": "terrain: {spacing_m: .nan}\n",
    "spacing_inf.yaml": "terrain: {spacing_m: .inf}\n",
    "seed_2_63.yaml": "run: {seed: 9223372036854775808}\n",
    "seed_negative.yaml": "run: {seed: -1}\n",
    "seed_float.yaml": "run: {seed: 1.0e+30}\n",
    "reps_zero.yaml": "run: {replications: 0}\n",
    "reps_huge.yaml": "run: {replications: 10000000000}\n",
    "reps_googol.yaml": "run: {replications: 1" + "0" * 100 + "}\n",
    "p_big.yaml": "errors: {recognition: 1.5}\n",
    "p_negative.yaml": "errors: {recognition: -0.1}\n",
    "p_nan.yaml": "errors: {recognition: .nan}\n",
    "p_text.yaml": "errors: {advice: often}\n",
    "loss_two.yaml": "radio: {loss: 2}\n",
    "speed_zero.yaml": "swarm: {speed_mps: 0}\n",
    "model_bad.yaml": "model: nonsense\n",
    "engine_bad.yaml": "run: {engine: warp}\n",
    "sweep_size_range.yaml": "sweep: {swarm.size: 1-100000000}\n",
    "sweep_p_step.yaml": "sweep: {errors.recognition: '0-1:1e-9'}\n",
    "sweep_cells.yaml": "sweep: {swarm.size: 1-100, errors.recognition: '0-1:0.001'}\n",
    "sweep_unknown.yaml": "sweep: {swarm.sise: [1, 2]}\n",
    "sweep_scalar.yaml": "sweep: 5\n",
    "sweep_empty_list.yaml": "sweep: {swarm.size: []}\n",
    "sweep_bad_value.yaml": "sweep: {swarm.size: [1, 0]}\n",
    "sweep_inf_range.yaml": "sweep: {errors.recognition: '0-inf'}\n",
    "unknown_section.yaml": "swarms: {size: 3}\n",
    "unknown_key.yaml": "swarm: {sise: 3}\n",
    "top_list.yaml": "- swarm\n- size\n",
    "top_scalar.yaml": "42\n",
    "section_scalar.yaml": "swarm: 3\n",
    "alias_bomb.yaml": (
        'a: &a ["x","x","x","x","x","x","x","x","x"]\n'
        + "".join(
            f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},"
            f"*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)}]\n"
            for i in range(8)
        )
    ),
    "unsafe_tag.yaml": "swarm: !!python/object/apply:os.system ['echo pwned']\n",
    "deep_nesting.yaml": "x: " + "[" * 5000 + "]" * 5000 + "\n",
    "nul_byte.yaml": "swarm: {size: 3}\x00\n",
    "duplicate_keys.yaml": "swarm: {size: 3}\nswarm: {size: 4}\n",
    "not_utf8.yaml": b"swarm: {size: 3}\n# \xff\xfe\n",
    "empty.yaml": "",
    "only_comment.yaml": "# nothing\n",
    "tabs.yaml": "swarm:\n\tsize: 3\n",
    "bad_yaml.yaml": "swarm: {size: 3\n",
    "binary.yaml": bytes(range(256)) * 4,
    "graphml_no_file.yaml": "terrain: {kind: graphml}\n",
    "legacy_on_file.yaml": "terrain: {kind: legacy, file: good.yaml}\n",
    "terrain_dev_zero.yaml": "terrain: {kind: graphml, file: /dev/zero}\n",
    "terrain_missing.yaml": "terrain: {kind: osm, file: nowhere.osm}\n",
    "terrain_folder.yaml": "terrain: {kind: graphml, file: .}\n",
    "terrain_fifo.yaml": "terrain: {kind: osm, file: fifo.osm}\n",
    "bbox_bad.yaml": "terrain: {kind: osm, bbox: [7, 95, 6, 96]}\n",
    "point_bad.yaml": "terrain: {kind: osm, point: [1000, 7]}\n",
    "osm_two_sources.yaml": "terrain: {kind: osm, bbox: [7, 45, 7.1, 45.1], place: Turin}\n",
    "ids_empty.yaml": "landmarks: {select: ids}\n",
    "ids_unknown.yaml": GOOD + "landmarks: {select: ids, ids: [nope, r0c0]}\n",
    "tags_on_grid.yaml": "landmarks: {select: tags}\n",
    "explicit_short.yaml": "mission: {kind: explicit, landmarks: [r0c0]}\n",
    "segments_too_many.yaml": "terrain: {rows: 2, cols: 2}\nmission: {segments: 50}\n",
    "fraction_zero.yaml": "landmarks: {select: random, fraction: 0}\n",
    "blackout_bad.yaml": "faults: {blackouts: [{start_s: -1}]}\n",
    "name_list.yaml": "name: [a, b]\n",
}


def _write(path: Path, content: str | bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")


def _mavsim_graphml(
    path: Path,
    *,
    node_attr: dict | None = None,
    edge_attr: dict | None = None,
    graph_attr: dict | None = None,
    drop_xy: bool = False,
) -> None:
    """A mavsim GraphML path graph a-b-c with one attribute overridden."""
    g = nx.Graph(mavsim_terrain=1, name="t", source="test", notes="[]", landmark_flags="[]")
    g.graph.update(graph_attr or {})
    for i, n in enumerate("abc"):
        attrs: dict = {} if drop_xy and n == "b" else {"x": float(100 * i), "y": 0.0}
        if n == "b":
            attrs.update(node_attr or {})
        g.add_node(n, **attrs)
    g.add_edge("a", "b", length_m=100.0)
    g.add_edge("b", "c", **{"length_m": 100.0, **(edge_attr or {})})
    nx.write_graphml(g, path)


def _osmnx_graphmls(folder: Path) -> None:
    """osmnx GraphML files (written by osmnx from the blocks fixture), one fault each."""
    import osmnx as ox

    g = ox.graph_from_xml(BLOCKS_OSM, simplify=False, retain_all=True)
    good = folder / "osmnx_good.graphml"
    ox.save_graphml(g, good)
    text = good.read_text(encoding="utf-8")
    # osmnx writes node attributes as <data key="dN">value</data>: find the y key of node 1000
    keys = dict(re.findall(r'<key id="(d\d+)" for="node" attr.name="(\w+)"', text))
    ykey = next(k for k, name in keys.items() if name == "y")
    xkey = next(k for k, name in keys.items() if name == "x")
    node = re.search(r'<node id="1000">.*?</node>', text, re.S)
    assert node is not None
    block = node.group(0)
    far = re.sub(rf'<data key="{ykey}">[^<]*</data>', f'<data key="{ykey}">1000</data>', block)
    bare = re.sub(rf'\s*<data key="({xkey}|{ykey})">[^<]*</data>', "", block)
    (folder / "osmnx_lat_1000.graphml").write_text(text.replace(block, far))
    (folder / "osmnx_no_xy.graphml").write_text(text.replace(block, bare))
    assert ">epsg:4326<" in text
    (folder / "osmnx_bad_crs.graphml").write_text(text.replace(">epsg:4326<", ">bogus<"))


def _legacy(folder: Path, vertices: str, edges: str) -> None:
    folder.mkdir(parents=True)
    (folder / "vertices.txt").write_text(vertices)
    (folder / "edges.txt").write_text(edges)


_V = "ln1n 0 0\nn2n 1 0\nln3n 2 0\n"
_E = "n1n n2n 100\nn2n n3n 100\n"


def build(folder: Path) -> Path:
    """Write every hostile input under ``folder``; return it."""
    for name, text in SCENARIOS.items():
        _write(folder / name, text)
    _write(folder / "big.yaml", "# " + "x" * 3_000_000 + "\n")
    os.mkfifo(folder / "fifo.yaml")
    os.mkfifo(folder / "fifo.osm")
    os.mkfifo(folder / "fifo.graphml")
    (folder / "a_folder.yaml").mkdir()
    (folder / "file").write_text("not a folder\n")

    g = folder / "graphml"
    g.mkdir()
    _mavsim_graphml(g / "good.graphml")
    _mavsim_graphml(g / "negative_length.graphml", edge_attr={"length_m": -5.0})
    _mavsim_graphml(g / "zero_length.graphml", edge_attr={"length_m": 0.0})
    _mavsim_graphml(g / "nan_length.graphml", edge_attr={"length_m": float("nan")})
    _mavsim_graphml(g / "text_length.graphml", edge_attr={"length_m": "long"})
    _mavsim_graphml(g / "x_abc.graphml", node_attr={"x": "abc"})
    _mavsim_graphml(g / "x_nan.graphml", node_attr={"x": float("nan")})
    _mavsim_graphml(g / "y_inf.graphml", node_attr={"y": float("inf")})
    _mavsim_graphml(g / "x_far.graphml", node_attr={"x": 1e300})
    _mavsim_graphml(g / "no_xy.graphml", drop_xy=True)
    _mavsim_graphml(g / "tags_bad_json.graphml", node_attr={"tags": "{not json"})
    _mavsim_graphml(g / "tags_list.graphml", node_attr={"tags": "[1, 2]"})
    _mavsim_graphml(g / "line_negative.graphml", node_attr={"line": -4})
    _mavsim_graphml(g / "flags_bad.graphml", graph_attr={"landmark_flags": "{oops"})
    _mavsim_graphml(g / "notes_bad.graphml", graph_attr={"notes": "12"})
    _osmnx_graphmls(g)
    plain = nx.Graph()
    plain.add_edge("a", "b")
    nx.write_graphml(plain, g / "foreign.graphml")
    (g / "not_xml.graphml").write_text("this is not XML at all\n")
    (g / "empty.graphml").write_text("")
    (g / "truncated.graphml").write_text((g / "good.graphml").read_text()[:300])

    leg = folder / "legacy"
    _legacy(leg / "good", _V, _E)
    _legacy(leg / "nan_coordinate", "ln1n 0 0\nn2n nan 0\nln3n 2 0\n", _E)
    _legacy(leg / "inf_coordinate", "ln1n 0 0\nn2n 1 inf\nln3n 2 0\n", _E)
    _legacy(leg / "text_coordinate", "ln1n 0 0\nn2n one 0\nln3n 2 0\n", _E)
    _legacy(leg / "columns", "ln1n 0 0 7\nn2n 1 0\nln3n 2 0\n", _E)
    _legacy(leg / "unknown_vertex", _V, "n1n n9n 100\n")
    _legacy(leg / "negative_weight", _V, "n1n n2n -100\nn2n n3n 100\n")
    _legacy(leg / "zero_weight", _V, "n1n n2n 0\nn2n n3n 100\n")
    _legacy(leg / "nan_weight", _V, "n1n n2n nan\nn2n n3n 100\n")
    _legacy(leg / "self_loop", _V, "n1n n1n 100\n")
    _legacy(leg / "duplicate_vertex", _V + "n2n 5 5\n", _E)
    _legacy(leg / "no_edges", _V, "\n")
    (leg / "missing_edges").mkdir()
    (leg / "missing_edges" / "vertices.txt").write_text(_V)
    (leg / "fifo_vertices").mkdir()
    os.mkfifo(leg / "fifo_vertices" / "vertices.txt")
    (leg / "fifo_vertices" / "edges.txt").write_text(_E)

    osm = folder / "osm"
    osm.mkdir()
    text = BLOCKS_OSM.read_text(encoding="utf-8")
    first = 'lat="45.0000000" lon="7.0000000"'
    assert first in text
    (osm / "good.osm").write_text(text)
    (osm / "lat_1000.osm").write_text(text.replace(first, 'lat="1000" lon="7.0000000"', 1))
    (osm / "lon_500.osm").write_text(text.replace(first, 'lat="45.0000000" lon="500"', 1))
    (osm / "lat_text.osm").write_text(text.replace(first, 'lat="north" lon="7.0000000"', 1))
    (osm / "lat_nan.osm").write_text(text.replace(first, 'lat="nan" lon="7.0000000"', 1))
    (osm / "not_xml.osm").write_text("<osm><node id=\n")
    (osm / "empty.osm").write_text("")
    (osm / "no_highways.osm").write_text(
        '<?xml version="1.0"?><osm version="0.6"><node id="1" lat="45" lon="7"/>'
        '<node id="2" lat="45.001" lon="7"/><way id="3"><nd ref="1"/><nd ref="2"/>'
        '<tag k="building" v="yes"/></way></osm>\n'
    )
    (osm / "garbage.osm.bz2").write_bytes(b"BZh91AY&SY not really bzip2")
    (osm / "truncated.osm.bz2").write_bytes(bz2.compress(text.encode())[:200])
    return folder
