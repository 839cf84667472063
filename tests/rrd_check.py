#!/usr/bin/env python3
"""Independent read-back check of a facetwin .rrd file, with rerun's own tools.

Checks, each counted as passed or failed:
  - `rerun rrd verify FILE` succeeds (the file decodes and has its footer);
  - every --entity is present; every --static entity has a static (timeless) Boxes3D,
    Cylinders3D or Mesh3D;
  - the `sim_time` timeline has --rows rows (default: the number of rows in --csv; with
    --csv-rows-at-least, at least that many: poses sampled at instants of their own add rows);
  - each --compare ENTITY=COLUMN scalar series equals the CSV column sample by sample
    (matched on time), to |a - b| <= tol + rtol * |b|; an empty CSV field must have no sample;
  - each --compare-latest ENTITY=COLUMN@TOL: at every CSV time the latest sample logged at or
    before it (what the viewer shows) is within TOL of the CSV value (a series logged only
    when it changed by more than its resolution);
  - the file carries a blueprint (rerun's viewer layout, a store of its own) with a view of
    each --blueprint-view CLASS:NAME (class as rerun names it, e.g. Spatial3D, TimeSeries; NAME a
    part of the view's name), and each --blueprint-query entity in some view's contents;
  - every --text entity has at least one text line, containing --text-contains if given.

Usage:
  rrd_check.py RUN.rrd [--csv timeseries.csv] [--rows N] [--entity PATH]... [--static PATH]...
               [--compare ENTITY=COLUMN]... [--compare-latest ENTITY=COLUMN@TOL]...
               [--blueprint-view CLASS:NAME]... [--blueprint-query PATH]...
               [--text PATH] [--text-contains S] [--verify-only]

Ends with the line "N passed, M failed"; exits non-zero when anything failed.
"""

from __future__ import annotations

import argparse
import bisect
import csv
import math
import subprocess
import sys
from pathlib import Path

TIMELINE = "sim_time"
VERIFY_TIMEOUT_S = 120
SHAPE_ARCHETYPES = ("Boxes3D", "Cylinders3D", "Mesh3D")


class Checks:
    def __init__(self) -> None:
        self.passed = 0
        self.failed = 0

    def check(self, ok: bool, what: str, detail: str = "") -> bool:
        if ok:
            self.passed += 1
            print(f"ok   {what}")
        else:
            self.failed += 1
            print(f"FAIL {what}" + (f": {detail}" if detail else ""))
        return ok


def rerun_verify(path: Path) -> tuple[bool, str]:
    try:
        proc = subprocess.run(
            ["timeout", str(VERIFY_TIMEOUT_S), "rerun", "rrd", "verify", str(path)],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=VERIFY_TIMEOUT_S + 10,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        return False, str(e)
    out = (proc.stdout + proc.stderr).strip()
    return proc.returncode == 0 and "Missing RRD footer" not in out, out


def read_csv(path: Path) -> tuple[list[float], dict[str, list[str]]]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    times = [float(r["time_s"]) for r in rows]
    columns = {name: [r[name] for r in rows] for name in (rows[0].keys() if rows else [])}
    return times, columns


def time_key_s(t: float) -> int:
    """Times to whole microseconds: the CSV prints time_s with 6 decimals."""
    return round(t * 1e6)


def scalar_series(store, entity: str) -> dict[int, float]:
    """{time in µs: value} of a Scalars entity on the sim_time timeline."""
    df = store.reader(index=TIMELINE, contents=entity).to_pandas()
    column = f"{entity}:Scalars:scalars"
    if column not in df.columns:
        return {}
    series: dict[int, float] = {}
    for t, v in zip(df[TIMELINE], df[column]):
        if v is None or (hasattr(v, "__len__") and len(v) == 0):
            continue
        series[time_key_s(t.total_seconds())] = float(v[0])
    return series


def blueprint_views(path: Path) -> list[tuple[str, str, list[str]]] | None:
    """(class, name, content queries) of every view in the file's blueprint; None without one."""
    import rerun as rr

    reader = rr.experimental.RrdReader(str(path))
    blueprints = reader.blueprints()
    if not blueprints:
        return None
    store = reader.stream(store=blueprints[0]).collect()
    df = store.reader(index="blueprint").to_pandas()

    def first(column: str) -> str | None:
        if column not in df.columns:
            return None
        for v in df[column]:
            if v is not None and len(v):
                return str(v[0])
        return None

    def all_values(column: str) -> list[str]:
        if column not in df.columns:
            return []
        return [str(q) for v in df[column] if v is not None for q in v]

    views = []
    for column in df.columns:
        if column.endswith(":ViewBlueprint:class_identifier"):
            view = column.split(":", 1)[0]
            views.append(
                (
                    first(column) or "",
                    first(f"{view}:ViewBlueprint:display_name") or "",
                    all_values(f"{view}/ViewContents:ViewContents:query"),
                )
            )
    return views


def static_shapes(store, entity: str) -> list[str]:
    """The shape archetypes (Boxes3D, Cylinders3D, Mesh3D) logged statically at `entity`."""
    df = store.reader(index=None, contents=entity).to_pandas()
    found = []
    for archetype in SHAPE_ARCHETYPES:
        prefix = f"{entity}:{archetype}:"
        if any(col.startswith(prefix) and df[col].notna().any() for col in df.columns):
            found.append(archetype)
    return found


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rrd", type=Path)
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--rows", type=int)
    ap.add_argument("--entity", action="append", default=[])
    ap.add_argument("--static", action="append", default=[])
    ap.add_argument("--compare", action="append", default=[], metavar="ENTITY=COLUMN")
    ap.add_argument("--csv-rows-at-least", action="store_true")
    ap.add_argument("--compare-latest", action="append", default=[], metavar="ENTITY=COLUMN@TOL")
    ap.add_argument("--blueprint-view", action="append", default=[], metavar="CLASS:NAME")
    ap.add_argument("--blueprint-query", action="append", default=[], metavar="PATH")
    ap.add_argument("--text", action="append", default=[])
    ap.add_argument("--text-contains")
    ap.add_argument("--tol", type=float, default=1e-6, help="absolute tolerance")
    ap.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance (CSV keeps 10 digits)")
    ap.add_argument("--verify-only", action="store_true")
    args = ap.parse_args()

    c = Checks()
    ok, out = rerun_verify(args.rrd)
    c.check(ok, f"rerun rrd verify {args.rrd.name}", out.splitlines()[-1] if out else "no output")
    if args.verify_only or not ok:
        return finish(c)

    import rerun as rr  # only needed past verification

    store = rr.experimental.RrdReader(str(args.rrd)).stream().collect()
    summary = store.summary()
    present = {line.split(" ", 1)[0] for line in summary.splitlines() if line.startswith("/")}
    static = {
        line.split(" ", 1)[0]
        for line in summary.splitlines()
        if line.startswith("/") and "static=True" in line
    }
    for entity in args.entity:
        c.check(entity in present, f"entity {entity} present", f"entities: {sorted(present)}")
    for entity in args.static:
        shapes = static_shapes(store, entity) if entity in static else []
        c.check(bool(shapes), f"static geometry at {entity} {shapes}", f"static entities: {sorted(static)}")

    csv_times: list[float] = []
    csv_columns: dict[str, list[str]] = {}
    if args.csv:
        csv_times, csv_columns = read_csv(args.csv)
    expected_rows = args.rows if args.rows is not None else (len(csv_times) if args.csv else None)
    if expected_rows is not None:
        n = store.reader(index=TIMELINE).count()
        if args.csv_rows_at_least and args.rows is None:
            c.check(n >= expected_rows, f"{n} rows on the {TIMELINE} timeline", f"expected at least {expected_rows}")
        else:
            c.check(n == expected_rows, f"{n} rows on the {TIMELINE} timeline", f"expected {expected_rows}")

    for spec in args.compare:
        entity, _, column = spec.partition("=")
        if column not in csv_columns:
            c.check(False, f"{entity} == csv {column}", f"no column {column} in {args.csv}")
            continue
        got = scalar_series(store, entity)
        bad = []
        for t, field in zip(csv_times, csv_columns[column]):
            key = time_key_s(t)
            if field == "":
                if key in got:
                    bad.append(f"t={t}: {got[key]} logged where the CSV has no estimate")
                continue
            want = float(field)
            have = got.get(key)
            if have is None or not math.isclose(have, want, rel_tol=args.rtol, abs_tol=args.tol):
                bad.append(f"t={t}: rrd {have} csv {want}")
        expected = sum(1 for f in csv_columns[column] if f != "")
        c.check(
            not bad and len(got) == expected,
            f"{entity} == csv {column} ({len(got)} samples)",
            f"{len(bad)} mismatches, first {bad[:3]}; {len(got)} logged vs {expected} in csv",
        )

    for spec in args.compare_latest:
        entity, _, rest = spec.partition("=")
        column, _, tol = rest.partition("@")
        if column not in csv_columns:
            c.check(False, f"{entity} ~ csv {column}", f"no column {column} in {args.csv}")
            continue
        got = sorted(scalar_series(store, entity).items())
        times = [t for t, _ in got]
        bad = []
        for t, field in zip(csv_times, csv_columns[column]):
            if field == "":
                continue
            k = bisect.bisect_right(times, time_key_s(t)) - 1
            have = got[k][1] if k >= 0 else None
            if have is None or abs(have - float(field)) > float(tol):
                bad.append(f"t={t}: shown {have} csv {field}")
        c.check(
            bool(got) and not bad,
            f"{entity} shows csv {column} within {tol} ({len(got)} samples for {len(csv_times)} rows)",
            f"{len(bad)} mismatches, first {bad[:3]}",
        )

    if args.blueprint_view or args.blueprint_query:
        views = blueprint_views(args.rrd)
        c.check(views is not None, "a blueprint is stored", "the file holds no blueprint store")
        views = views or []
        for spec in args.blueprint_view:
            cls, _, name = spec.partition(":")
            c.check(
                any(v[0] == cls and name in v[1] for v in views),
                f"blueprint view {cls} named *{name}*",
                f"views: {[(v[0], v[1]) for v in views]}",
            )
        for query in args.blueprint_query:
            c.check(
                any(any(query in q for q in v[2]) for v in views),
                f"blueprint view showing {query}",
                f"contents: {[v[2] for v in views]}",
            )

    for entity in args.text:
        df = store.reader(index=TIMELINE, contents=entity).to_pandas()
        column = f"{entity}:TextLog:text"
        lines = [str(v[0]) for v in df[column] if v is not None and len(v)] if column in df.columns else []
        want = args.text_contains
        c.check(
            bool(lines) and (want is None or any(want in line for line in lines)),
            f"text at {entity}" + (f" containing {want!r}" if want else ""),
            f"lines: {lines[:5]}",
        )
    return finish(c)


def finish(c: Checks) -> int:
    print(f"{c.passed} passed, {c.failed} failed")
    return 0 if c.failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
