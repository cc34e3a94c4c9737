"""One replication as plain JSON for the browser viewer (:mod:`mavsim.viewer`).

Everything the page shows is computed here from the reconstruction and the replication's
records, so the page only draws and counts: positions in metres rounded to 0.1 m, times
in seconds rounded to 1 ms, energies in joules. Landmarks are named by their OSM ``name``,
else by the streets that meet there, else by a short index (``L12``).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from mavsim.flight import Flight
    from mavsim.records import DecisionRecord

__all__ = ["END_LABELS", "LOSS_REASONS", "flight_data", "flight_events", "landmark_names"]

#: How a MAV's flight ended, as the page says it.
END_LABELS: dict[str, str] = {
    "success": "arrived at the target",
    "wrong": "stopped at a wrong landmark it believed to be the target",
    "lost": "lost",
    "failed": "lost (failure or battery)",
}

#: Why MAVs are lost, in the words of docs/model.md ("Consequence of a wrong decision").
LOSS_REASONS: dict[str, str] = {
    "wrong_decision": "its group adopted a wrong {kind} value at {where}; under "
    "on_error: abort a group that adopts a wrong value is lost at once",
    "split_wrong": "it split off group {group} on a wrong {kind} value at {where} (the "
    "group's majority was right, but this MAV's votes did not reach a quorum for it); under "
    "on_error: abort a group that adopts a wrong value is lost at once",
    "retries": "its group gave up: out of retries (backtrack) or over the leg limit "
    "of 20 (k + L) legs",
    "failed": "the MAV failed in flight or ran out of battery (faults.failure_rate_per_s, "
    "swarm.battery_j) and dropped out of its group",
    "wrong_target": "its group believed it had reached the target at {where}, a wrong "
    "landmark: the mission fails for these MAVs",
}

#: End kinds of :data:`mavsim.flight.END_KINDS` as the page names them.
_END_KIND = {"success": "arrived", "wrong": "wrong", "lost": "lost", "failed": "failed"}

#: Colour-blind-safe group colours (Okabe-Ito without yellow, then Tol's muted set).
GROUP_COLOURS: tuple[str, ...] = (
    "#0072B2",
    "#D55E00",
    "#009E73",
    "#CC79A7",
    "#56B4E9",
    "#E69F00",
    "#332288",
    "#882255",
    "#117733",
    "#44AA99",
    "#AA4499",
    "#661100",
)


def _r(v: float, nd: int = 1) -> float:
    return round(float(v), nd)


def _street_names(value: Any) -> list[str]:
    # osmnx gives a str, or a list where ways were simplified or consolidated together
    if isinstance(value, str):  # the terrain joins the names of merged ways with " / "
        return [v.strip() for v in value.split(" / ") if v.strip()]
    if isinstance(value, list | tuple):
        return [str(v) for v in value if isinstance(v, str) and v.strip()]
    return []


def landmark_names(flight: Flight) -> dict[str, str]:
    """Landmark id -> a readable name (OSM name, the streets meeting there, or ``L<i>``).

    Street names come from the terrain's edge ``name`` attribute (OSM terrains); the two
    most frequent names at a node make ``"Bank St & Sunnyside Ave"``. Names that several
    landmarks share get their index appended so that every label is unique.
    """
    g = flight.terrain.graph
    names: dict[str, str] = {}
    for i, lm in enumerate(flight.lgraph.landmarks, start=1):
        tags = g.nodes[lm].get("tags") or {}
        own = tags.get("name") if isinstance(tags, dict) else None
        label = own if isinstance(own, str) and own.strip() else ""
        if not label:
            streets: Counter[str] = Counter()
            for _, _, d in g.edges(lm, data=True):
                streets.update(set(_street_names(d.get("name"))))
            top = [n for n, _ in sorted(streets.items(), key=lambda kv: (-kv[1], kv[0]))[:2]]
            label = " & ".join(sorted(top))
        names[lm] = label or f"L{i}"
    seen = Counter(names.values())
    index = {lm: i for i, lm in enumerate(flight.lgraph.landmarks, start=1)}
    return {lm: (f"{n} (L{index[lm]})" if seen[n] > 1 else n) for lm, n in names.items()}


def _groups_around(flight: Flight, time_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Group ids just before and just after `time_s` (decisions are instantaneous)."""
    eps = 1e-6
    return flight.groups(time_s - eps), flight.groups(time_s + eps)


def _quorum(flight: Flight, d: DecisionRecord) -> dict[str, Any]:
    scn = flight.scenario
    how = str(scn.decision.quorum)
    rule = str(scn.decision.rule)
    if how == "heard":  # each MAV counts the votes it received: no one number for the group
        return {"how": how, "of": None, "need": None, "rule": rule}
    n = flight.swarm_size if how == "planned" else int(d.group_size)
    return {"how": how, "of": n, "need": math.ceil(n / 2), "rule": rule}


def _decisions(flight: Flight, names: dict[str, str], node_ix: dict[str, int]) -> list[Any]:
    out = []
    for d in flight.decisions:
        votes = json.loads(d.votes) if d.votes else {}
        ranked = sorted(votes.items(), key=lambda kv: (-kv[1], kv[0]))
        before, after = _groups_around(flight, d.time_s)
        members = [
            j
            for j in range(flight.swarm_size)
            if int(before[j]) == d.group and flight.end_kind(j, d.time_s - 1e-6) == "active"
        ]
        went: dict[str, list[int]] = {}
        for j in members:
            kind = flight.end_kind(j, d.time_s + 1e-6)
            where = f"group {int(after[j])}" if kind == "active" else END_LABELS[kind]
            went.setdefault(where, []).append(j + 1)
        out.append(
            {
                "t": _r(d.time_s, 3),
                "group": int(d.group),
                "node": node_ix[d.landmark],
                "where": names.get(d.landmark, d.landmark),
                "kind": d.kind,
                "segment": int(d.segment),
                "votes": [[names.get(k, k), int(v)] for k, v in ranked],
                "chosen": names.get(d.chosen, d.chosen),
                "correct_value": names.get(d.correct_value, d.correct_value),
                "correct": bool(d.correct),
                "size": int(d.group_size),
                "quorum": _quorum(flight, d),
                "members": [j + 1 for j in members],
                "went": [[k, v] for k, v in sorted(went.items())],
            }
        )
    return out


def _loss_reason(flight: Flight, mav: int, kind: str, time_s: float, names: dict[str, str]) -> str:
    """Why MAV `mav` ended as `kind` at `time_s` (LOSS_REASONS)."""
    pos_lm = None
    for d in flight.decisions:
        if abs(d.time_s - time_s) < 1e-6:
            pos_lm = d
    if kind == "failed":
        return LOSS_REASONS["failed"]
    if kind == "wrong":
        where = names.get(pos_lm.landmark, pos_lm.landmark) if pos_lm else "a landmark"
        return LOSS_REASONS["wrong_target"].format(where=where)
    if kind == "lost" and flight.scenario.decision.on_error == "abort" and pos_lm is not None:
        where = names.get(pos_lm.landmark, pos_lm.landmark)
        if pos_lm.correct:
            return LOSS_REASONS["split_wrong"].format(
                kind=pos_lm.kind, where=where, group=pos_lm.group
            )
        return LOSS_REASONS["wrong_decision"].format(kind=pos_lm.kind, where=where)
    return LOSS_REASONS["retries"]


def flight_events(flight: Flight, names: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Splits, wrong decisions, losses and arrivals of `flight`, in time order.

    Each is a dict with ``t`` (s), ``kind`` (``split``, ``wrong``, ``lost``, ``failed``,
    ``arrived``, ``wrong_landmark``), ``x``, ``y`` (m), ``count`` (splits or MAVs),
    ``text`` (what happened) and ``reason`` (why, in the words of docs/model.md).
    """
    names = landmark_names(flight) if names is None else names
    pos = flight.terrain.positions()
    ev: list[dict[str, Any]] = []
    for t, parent, kids, lm in flight.splits:
        x, y = pos[lm]
        ev.append(
            {
                "t": _r(t, 3),
                "kind": "split",
                "x": _r(x),
                "y": _r(y),
                "count": len(kids) - 1,
                "text": f"group {parent} split into {len(kids)} at {names.get(lm, lm)}",
                "reason": "its MAVs ended the vote on different values (radio loss or "
                "latency, or no majority) and fly on as separate groups",
            }
        )
    for d in flight.decisions:
        if not d.correct:
            x, y = pos[d.landmark]
            ev.append(
                {
                    "t": _r(d.time_s, 3),
                    "kind": "wrong",
                    "x": _r(x),
                    "y": _r(y),
                    "count": 1,
                    "text": f"wrong {d.kind} decision of group {d.group} at "
                    f"{names.get(d.landmark, d.landmark)}: "
                    f"{names.get(d.chosen, d.chosen)} instead of "
                    f"{names.get(d.correct_value, d.correct_value)}",
                    "reason": "the majority (or the MAVs' own readings without a quorum) "
                    "settled on a wrong value",
                }
            )
    by_end: dict[tuple[float, str, float, float], list[int]] = {}
    for mav, (t, kind, x, y) in sorted(flight.ends.items()):
        key = (_r(t, 3), kind, _r(x, 0), _r(y, 0))
        by_end.setdefault(key, []).append(mav)
    for (t, kind, _, _), mavs in by_end.items():
        first = mavs[0]
        _, _, x, y = flight.ends[first]
        label = {"success": "arrived", "wrong": "wrong_landmark"}.get(kind, kind)
        ev.append(
            {
                "t": t,
                "kind": label,
                "x": _r(x),
                "y": _r(y),
                "count": len(mavs),
                "text": f"MAV {', '.join(str(j + 1) for j in mavs)} {END_LABELS[kind]}",
                "reason": ""
                if kind == "success"
                else _loss_reason(flight, first, kind, float(flight.ends[first][0]), names),
            }
        )
    # at one instant: the split, then the wrong decision, then what became of the MAVs
    rank = {"split": 0, "wrong": 1}
    ev.sort(key=lambda e: (e["t"], rank.get(e["kind"], 2)))
    return ev


def _record(flight: Flight) -> dict[str, Any]:
    rec = flight.record
    assert rec is not None
    out = {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in asdict(rec).items()
    }
    kinds = Counter(k for _, k, _, _ in flight.ends.values())
    out["arrived"] = kinds["success"]
    out["at_wrong_landmark"] = kinds["wrong"]
    out["wrong_decisions"] = sum(not d.correct for d in flight.decisions)
    return out


def flight_data(flight: Flight) -> dict[str, Any]:
    """Everything the viewer page shows about one simulated replication, as JSON types.

    Parameters
    ----------
    flight : Flight
        A simulated replication (:func:`mavsim.flight.reconstruct`).

    Returns
    -------
    dict
        Keys ``meta``, ``nodes`` (flat x, y in m), ``edges`` (flat node index pairs),
        ``landmarks`` (node indices and names), ``plan`` (node indices of the waypoints),
        ``tracks`` (per MAV, flat ``t, x, y, group`` keyframes), ``groups``,
        ``decisions``, ``events``, ``ends`` (per MAV ``[time_s, kind]`` or null),
        ``energy`` (pieces ``t0_s, t1_s, energy_j, mav``) and ``record`` (the
        replication's record, with ``arrived``, ``at_wrong_landmark`` and
        ``wrong_decisions`` added).
    """
    from mavsim.errors import InputError

    if not flight.simulated or flight.record is None:
        raise InputError("viewer: the flight was not simulated")
    scn = flight.scenario
    g = flight.terrain.graph
    nodes = list(g.nodes)
    node_ix = {n: i for i, n in enumerate(nodes)}
    pos = flight.terrain.positions()
    flat_xy = [_r(c) for n in nodes for c in pos[n]]
    flat_edges = [node_ix[a] if k == 0 else node_ix[b] for a, b in g.edges() for k in (0, 1)]
    names = landmark_names(flight)
    tracks = [
        [_r(v, 3) if c == 0 else _r(v) for row in k for c, v in enumerate(row)]
        for k in flight.keys
    ]
    gids = sorted({int(row[3]) for k in flight.keys for row in k} | {0})
    parents = {kid: parent for _, parent, kids, _ in flight.splits for kid in kids}
    born = {kid: t for t, _, kids, _ in flight.splits for kid in kids}
    groups = [
        {
            "id": gid,
            "colour": GROUP_COLOURS[gid % len(GROUP_COLOURS)],
            "parent": parents.get(gid),
            "born_s": _r(born.get(gid, 0.0), 3),
        }
        for gid in gids
    ]
    pieces = flight.energy_pieces
    mav_of = (
        flight.energy_mav if len(flight.energy_mav) == len(pieces) else np.full(len(pieces), -1)
    )
    legacy = scn.energy.model == "legacy_quadratic"
    rec = _record(flight)
    title = f"mavsim replay: {scn.name}, replication {flight.replication} (seed {scn.run.seed})"
    radio = scn.radio
    return {
        "meta": {
            "title": title,
            "scenario": scn.name,
            "model": scn.model,
            "replication": flight.replication,
            "seed": int(scn.run.seed),
            "swarm_size": flight.swarm_size,
            "recognition": float(scn.errors.recognition),
            "advice": float(scn.errors.advice),
            "on_error": str(scn.decision.on_error),
            "radio": str(radio.model),
            "range_m": float(radio.range_m) if radio.model == "disk" else None,
            "loss": float(radio.loss),
            "duration_s": _r(flight.duration_s, 3),
            "energy_unit": "W·m" if legacy else "J",
            "mission": f"{flight.mission.kind}, {flight.mission.segments} segments",
        },
        "nodes": flat_xy,
        "edges": flat_edges,
        "landmarks": {
            "node": [node_ix[lm] for lm in flight.lgraph.landmarks],
            "name": [names[lm] for lm in flight.lgraph.landmarks],
        },
        "plan": [node_ix[w] for w in flight.mission.waypoints],
        "tracks": tracks,
        "groups": groups,
        "decisions": _decisions(flight, names, node_ix),
        "events": flight_events(flight, names),
        "ends": [
            [_r(flight.ends[j][0], 3), _END_KIND[flight.ends[j][1]]] if j in flight.ends else None
            for j in range(flight.swarm_size)
        ],
        "energy": [
            [_r(a, 3), _r(b, 3), _r(e, 3), int(j)]
            for (a, b, e), j in zip(pieces.tolist(), mav_of.tolist(), strict=True)
        ],
        "record": rec,
    }
